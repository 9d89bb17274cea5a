#include <catch2/catch.hpp>

#include "nn/loss.h"

using namespace tcrl;

namespace {

void check_loss_gradient(nn::LossKind kind, float delta, nn::Vector error) {
  nn::Vector grad(error.size()), scratch(error.size());
  nn::regression_loss(kind, delta, error, grad);
  for (Eigen::Index i = 0; i < error.size(); ++i) {
    const double eps = 1e-3;
    nn::Vector up = error, down = error;
    up[i] += eps;
    down[i] -= eps;
    const double fd = (double(nn::regression_loss(kind, delta, up, scratch)) -
                       nn::regression_loss(kind, delta, down, scratch)) / (2 * eps);
    INFO("error " << error[i]);
    CHECK(grad[i] == Approx(fd).margin(1e-3));
  }
}

}  // namespace

TEST_CASE("MSE is the mean square and its gradient matches finite differences", "[nn][loss]") {
  nn::Vector e(4);
  e << 0.5f, -2.0f, 3.0f, 0.0f;
  nn::Vector grad(4);
  CHECK(nn::regression_loss(nn::LossKind::mse, 1.0f, e, grad) == Approx((0.25 + 4 + 9) / 4));
  CHECK(grad[1] == Approx(2 * -2.0 / 4));
  check_loss_gradient(nn::LossKind::mse, 1.0f, e);
}

TEST_CASE("Huber is quadratic inside delta and linear outside", "[nn][loss]") {
  nn::Vector e(4);
  e << 0.5f, -2.0f, 3.0f, 0.25f;
  nn::Vector grad(4);
  // 0.5*0.25, 1*(2-0.5), 1*(3-0.5), 0.5*0.0625
  CHECK(nn::regression_loss(nn::LossKind::huber, 1.0f, e, grad) ==
        Approx((0.125 + 1.5 + 2.5 + 0.03125) / 4));
  CHECK(grad[1] == Approx(-1.0 / 4));
  CHECK(grad[0] == Approx(0.5 / 4));
  check_loss_gradient(nn::LossKind::huber, 1.0f, e);
  check_loss_gradient(nn::LossKind::huber, 0.3f, e);
}
