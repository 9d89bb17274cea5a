// Adam (Kingma & Ba) with bias correction. The step counter advances once per
// optimiser step, for all parameters together; each Parameter owns its moments.
#pragma once

#include <cstdint>
#include <stdexcept>

#include "nn/mlp.h"

namespace tcrl::nn {

struct AdamConfig {
  float lr = 1e-3f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
};

class Adam {
 public:
  explicit Adam(AdamConfig config) : config_(config) {}

  // The largest gradient magnitude a step takes: its square, and so v, stays finite in
  // float32 (an inf in v makes Eigen's vectorised sqrt, and then the weight, NaN).
  static constexpr float kMaxGradient = 1e18f;

  // One update of every parameter of net from its current gradients:
  // m <- b1 m + (1-b1) g; v <- b2 v + (1-b2) g^2;
  // p <- p - lr * (m / (1-b1^t)) / (sqrt(v / (1-b2^t)) + eps).
  // Returns false, changing nothing, when a gradient is NaN or beyond kMaxGradient.
  bool step(Mlp& net);

  std::int64_t steps() const { return t_; }
  // A new learning rate for the steps to come; the moments stay.
  void set_lr(float lr) { config_.lr = lr; }
  // For restoring a checkpoint: the step counter the moments belong to.
  // Throws std::runtime_error on a negative count (a checkpoint that cannot be ours).
  void restore_steps(std::int64_t t) {
    if (t < 0) throw std::runtime_error("checkpoint's optimiser step count is negative");
    t_ = t;
  }

 private:
  AdamConfig config_;
  std::int64_t t_ = 0;
};

}  // namespace tcrl::nn
