// Central finite differences of a scalar loss with respect to a parameter tensor,
// compared with the analytic gradient a backward pass left in it.
#pragma once

#include <catch2/catch.hpp>
#include <functional>

#include "nn/parameter.h"

namespace tcrl::testing {

// loss() must recompute the loss (and may overwrite grads). analytic is the gradient to
// check, captured before the perturbations. Asserts |fd - analytic| <= atol + rtol |fd|.
inline void check_gradient(nn::Matrix& value, const nn::Matrix& analytic,
                           const std::function<double()>& loss, float eps = 1e-3f,
                           double atol = 2e-3, double rtol = 2e-2) {
  REQUIRE(value.rows() == analytic.rows());
  REQUIRE(value.cols() == analytic.cols());
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    const float saved = value.data()[i];
    value.data()[i] = saved + eps;
    const double up = loss();
    value.data()[i] = saved - eps;
    const double down = loss();
    value.data()[i] = saved;
    const double fd = (up - down) / (2.0 * eps);
    INFO("element " << i << ": finite difference " << fd << ", analytic " << analytic.data()[i]);
    REQUIRE(std::abs(fd - analytic.data()[i]) <= atol + rtol * std::abs(fd));
  }
}

}  // namespace tcrl::testing
