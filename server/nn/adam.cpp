#include "nn/adam.h"

#include <cmath>

namespace tcrl::nn {

bool Adam::step(Mlp& net) {
  bool usable = true;  // a NaN propagates into the maximum and compares false
  net.for_each_parameter([&](const Parameter& p) {
    usable = usable && p.grad.array().abs().maxCoeff<Eigen::PropagateNaN>() <= kMaxGradient;
  });
  if (!usable) return false;
  ++t_;
  const float b1 = config_.beta1;
  const float b2 = config_.beta2;
  const float m_correction = 1.0f / static_cast<float>(1.0 - std::pow(double(b1), double(t_)));
  const float v_correction = 1.0f / static_cast<float>(1.0 - std::pow(double(b2), double(t_)));
  net.for_each_parameter([&](Parameter& p) {
    auto g = p.grad.array();
    auto m = p.adam_m.array();
    auto v = p.adam_v.array();
    m = b1 * m + (1.0f - b1) * g;
    v = b2 * v + (1.0f - b2) * g.square();
    p.value.array() -= config_.lr * (m * m_correction) / ((v * v_correction).sqrt() + config_.eps);
  });
  return true;
}

}  // namespace tcrl::nn
