#include "nn/loss.h"

#include <cmath>

namespace tcrl::nn {

float regression_loss(LossKind kind, float huber_delta, const Eigen::Ref<const Vector>& error,
                      Eigen::Ref<Vector> grad) {
  const auto n = static_cast<float>(error.size());
  if (kind == LossKind::mse) {
    grad = (2.0f / n) * error;
    return error.squaredNorm() / n;
  }
  double total = 0.0;
  for (Eigen::Index i = 0; i < error.size(); ++i) {
    const float e = error[i];
    if (std::abs(e) <= huber_delta) {
      total += 0.5 * double(e) * e;
      grad[i] = e / n;
    } else {
      total += huber_delta * (std::abs(double(e)) - 0.5 * huber_delta);
      grad[i] = (e > 0 ? huber_delta : -huber_delta) / n;
    }
  }
  return static_cast<float>(total / n);
}

}  // namespace tcrl::nn
