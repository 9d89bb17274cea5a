// Helpers shared by the learning-core tests.
#pragma once

#include "gradient_check.h"
#include "nn/matrix.h"
#include "nn/rng.h"

namespace tcrl::testing {

inline nn::Matrix random_matrix(Eigen::Index rows, Eigen::Index cols, nn::Rng& rng, float scale = 1.0f) {
  std::uniform_real_distribution<float> u(-scale, scale);
  nn::Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

}  // namespace tcrl::testing
