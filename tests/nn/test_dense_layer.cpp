#include <catch2/catch.hpp>

#include "nn/dense_layer.h"
#include "nn_test_util.h"

using namespace tcrl;
using tcrl::testing::check_gradient;

namespace {

// L = sum(y .* weights), so dL/dy = weights.
double weighted_sum(nn::DenseLayer& layer, const nn::Matrix& x, const nn::Matrix& weights) {
  return static_cast<double>(layer.forward(x).cwiseProduct(weights).sum());
}

void check_layer(nn::Activation activation) {
  nn::Rng rng(7);
  nn::DenseLayer layer(3, 4, activation, nn::Init::glorot_uniform, 5, rng);
  layer.bias.value = testing::random_matrix(1, 4, rng);
  const nn::Matrix x = testing::random_matrix(5, 3, rng);
  const nn::Matrix dy = testing::random_matrix(5, 4, rng);

  layer.forward(x);
  const nn::Matrix dx = layer.backward(dy);
  CHECK(layer.backward(dy, nn::Gradients::parameters).rows() == 0);
  const nn::Matrix d_weight = layer.weight.grad;
  const nn::Matrix d_bias = layer.bias.grad;

  auto loss = [&] { return weighted_sum(layer, x, dy); };
  check_gradient(layer.weight.value, d_weight, loss);
  check_gradient(layer.bias.value, d_bias, loss);
  nn::Matrix x_var = x;
  check_gradient(x_var, dx, [&] { return weighted_sum(layer, x_var, dy); });
}

}  // namespace

TEST_CASE("an identity dense layer's gradients match finite differences", "[nn][gradient]") {
  check_layer(nn::Activation::identity);
}

TEST_CASE("a ReLU dense layer's gradients match finite differences", "[nn][gradient]") {
  check_layer(nn::Activation::relu);
}

TEST_CASE("a tanh dense layer's gradients match finite differences", "[nn][gradient]") {
  check_layer(nn::Activation::tanh);
}

TEST_CASE("a dense layer computes act(x W + b)", "[nn]") {
  nn::Rng rng(1);
  nn::DenseLayer layer(2, 2, nn::Activation::relu, nn::Init::he_uniform, 3, rng);
  layer.weight.value << 1, -1, 2, 0.5;
  layer.bias.value << 0.5, -3;
  nn::Matrix x(1, 2);
  x << 1, 2;
  const nn::Matrix y = layer.forward(x);
  CHECK(y(0, 0) == Approx(1 * 1 + 2 * 2 + 0.5));
  CHECK(y(0, 1) == 0.0f);  // -1 + 1 - 3 < 0
}

TEST_CASE("a dense layer rejects inputs of the wrong shape", "[nn]") {
  nn::Rng rng(1);
  nn::DenseLayer layer(3, 2, nn::Activation::relu, nn::Init::he_uniform, 4, rng);
  const nn::Matrix too_wide = nn::Matrix::Zero(2, 5), too_tall = nn::Matrix::Zero(5, 3);
  const nn::Matrix two_rows = nn::Matrix::Zero(2, 3);
  CHECK_THROWS_AS(layer.backward(nn::Matrix::Zero(2, 2)), std::invalid_argument);  // no forward yet
  CHECK_THROWS_AS(layer.forward(too_wide), std::invalid_argument);
  CHECK_THROWS_AS(layer.forward(too_tall), std::invalid_argument);
  CHECK_THROWS_AS(layer.forward(two_rows, 3), std::invalid_argument);  // more rows than x has
  layer.forward(two_rows);
  CHECK_THROWS_AS(layer.backward(nn::Matrix::Zero(3, 2)), std::invalid_argument);
}

TEST_CASE("He and Glorot uniform init stay inside their limits", "[nn]") {
  nn::Rng rng(3);
  nn::DenseLayer he(64, 32, nn::Activation::relu, nn::Init::he_uniform, 1, rng);
  nn::DenseLayer glorot(64, 32, nn::Activation::tanh, nn::Init::glorot_uniform, 1, rng);
  const float he_limit = std::sqrt(6.0f / 64);
  const float glorot_limit = std::sqrt(6.0f / (64 + 32));
  CHECK(he.weight.value.cwiseAbs().maxCoeff() <= he_limit);
  CHECK(he.weight.value.cwiseAbs().maxCoeff() > 0.9f * he_limit);
  CHECK(glorot.weight.value.cwiseAbs().maxCoeff() <= glorot_limit);
  CHECK(glorot.weight.value.cwiseAbs().maxCoeff() > 0.9f * glorot_limit);
  CHECK(he.bias.value.isZero());
}

TEST_CASE("the same seed initialises the same weights", "[nn]") {
  nn::Rng a(11), b(11), c(12);
  nn::DenseLayer la(4, 4, nn::Activation::relu, nn::Init::he_uniform, 1, a);
  nn::DenseLayer lb(4, 4, nn::Activation::relu, nn::Init::he_uniform, 1, b);
  nn::DenseLayer lc(4, 4, nn::Activation::relu, nn::Init::he_uniform, 1, c);
  CHECK(la.weight.value == lb.weight.value);
  CHECK(la.weight.value != lc.weight.value);
}

TEST_CASE("a copied layer needs a forward of its own before backward", "[nn]") {
  nn::Rng rng(2);
  nn::DenseLayer layer(3, 2, nn::Activation::relu, nn::Init::he_uniform, 4, rng);
  const nn::Matrix x = nn::Matrix::Ones(2, 3), dy = nn::Matrix::Ones(2, 2);
  layer.forward(x);
  nn::DenseLayer copy = layer;
  CHECK_THROWS_AS(copy.backward(dy), std::invalid_argument);
  CHECK_NOTHROW(layer.backward(dy));
  copy.forward(x);
  CHECK(nn::Matrix(copy.backward(dy)) == nn::Matrix(layer.backward(dy)));
}
