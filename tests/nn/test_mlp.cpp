#include <catch2/catch.hpp>

#include "nn/mlp.h"
#include "nn_test_util.h"

using namespace tcrl;

namespace {

nn::MlpSpec small_spec(nn::Activation hidden, nn::Activation output) {
  return {3, {5, 4}, 2, hidden, output};
}

}  // namespace

TEST_CASE("an MLP's parameter and input gradients match finite differences", "[nn][gradient]") {
  for (auto hidden : {nn::Activation::relu, nn::Activation::tanh}) {
    nn::Rng rng(5);
    nn::Mlp net(small_spec(hidden, nn::Activation::tanh), 6, rng);
    const nn::Matrix x = testing::random_matrix(6, 3, rng);
    const nn::Matrix dy = testing::random_matrix(6, 2, rng);
    auto loss = [&] { return double(net.forward(x).cwiseProduct(dy).sum()); };
    net.forward(x);
    const nn::Matrix dx = net.backward(dy, nn::Gradients::both);
    std::vector<nn::Matrix> grads;
    for (auto* p : net.parameters()) grads.push_back(p->grad);
    auto params = net.parameters();
    for (std::size_t i = 0; i < params.size(); ++i) testing::check_gradient(params[i]->value, grads[i], loss);
    nn::Matrix x_var = x;
    testing::check_gradient(x_var, dx, [&] { return double(net.forward(x_var).cwiseProduct(dy).sum()); });
  }
}

TEST_CASE("backward without parameter gradients leaves them untouched", "[nn]") {
  nn::Rng rng(2);
  nn::Mlp net(small_spec(nn::Activation::relu, nn::Activation::identity), 4, rng);
  const nn::Matrix x = testing::random_matrix(4, 3, rng);
  net.forward(x);
  const nn::Matrix dx_full = net.backward(nn::Matrix::Ones(4, 2), nn::Gradients::both);
  for (auto* p : net.parameters()) p->grad.setConstant(7.0f);
  net.forward(x);
  const nn::Matrix dx = net.backward(nn::Matrix::Ones(4, 2), nn::Gradients::input);
  CHECK(dx.isApprox(dx_full));
  for (auto* p : net.parameters()) CHECK((p->grad.array() == 7.0f).all());
}

TEST_CASE("backward for the parameters alone gives the same gradients and no dL/dx", "[nn]") {
  nn::Rng rng(6);
  nn::Mlp net(small_spec(nn::Activation::relu, nn::Activation::identity), 4, rng);
  const nn::Matrix x = testing::random_matrix(4, 3, rng);
  const nn::Matrix dy = testing::random_matrix(4, 2, rng);
  net.forward(x);
  net.backward(dy, nn::Gradients::both);
  std::vector<nn::Matrix> full;
  for (auto* p : net.parameters()) full.push_back(p->grad);
  net.forward(x);
  CHECK(net.backward(dy).rows() == 0);
  const auto params = net.parameters();
  for (std::size_t i = 0; i < params.size(); ++i) CHECK(params[i]->grad == full[i]);
}

TEST_CASE("an MLP keeps its own copy of the input for backward", "[nn]") {
  nn::Rng rng(8);
  nn::Mlp net(small_spec(nn::Activation::relu, nn::Activation::identity), 4, rng);
  nn::Matrix x = testing::random_matrix(4, 3, rng);
  const nn::Matrix dy = testing::random_matrix(4, 2, rng);
  net.forward(x);
  net.backward(dy);
  const nn::Matrix expected = net.parameters().front()->grad;
  net.forward(x);
  x.setConstant(100.0f);  // the caller reuses its buffer before backward
  net.backward(dy);
  CHECK(net.parameters().front()->grad == expected);
  CHECK_THROWS_AS(net.forward(nn::Matrix::Zero(5, 3)), std::invalid_argument);
  CHECK_THROWS_AS(net.forward(nn::Matrix::Zero(2, 4)), std::invalid_argument);
}

TEST_CASE("a hard copy makes two networks compute the same outputs", "[nn]") {
  nn::Rng rng(3);
  nn::Mlp a(small_spec(nn::Activation::relu, nn::Activation::identity), 2, rng);
  nn::Mlp b(small_spec(nn::Activation::relu, nn::Activation::identity), 2, rng);
  const nn::Matrix x = testing::random_matrix(2, 3, rng);
  const nn::Matrix ya = a.forward(x);
  CHECK_FALSE(nn::Matrix(b.forward(x)).isApprox(ya));
  b.copy_weights_from(a);
  CHECK(nn::Matrix(b.forward(x)) == ya);
}

TEST_CASE("a Polyak update moves each weight tau of the way", "[nn]") {
  nn::Rng rng(4);
  nn::Mlp online(small_spec(nn::Activation::relu, nn::Activation::identity), 1, rng);
  nn::Mlp target(small_spec(nn::Activation::relu, nn::Activation::identity), 1, rng);
  const nn::Matrix before = target.parameters()[0]->value;
  target.polyak_from(online, 0.25f);
  const nn::Matrix expected = 0.25f * online.parameters()[0]->value + 0.75f * before;
  CHECK(target.parameters()[0]->value.isApprox(expected));
}

TEST_CASE("copying between networks of different shapes throws", "[nn]") {
  nn::Rng rng(4);
  nn::Mlp a({3, {5}, 2}, 1, rng);
  nn::Mlp b({3, {6}, 2}, 1, rng);
  CHECK_THROWS_AS(a.copy_weights_from(b), std::invalid_argument);
  CHECK_THROWS_AS(a.polyak_from(b, 0.5f), std::invalid_argument);
}

TEST_CASE("gradient clipping scales the global norm down to the limit only", "[nn]") {
  nn::Rng rng(6);
  nn::Mlp net({2, {3}, 1}, 1, rng);
  for (auto* p : net.parameters()) p->grad.setConstant(1.0f);
  // 2*3 + 3 + 3*1 + 1 = 13 entries of 1: norm sqrt(13)
  CHECK(net.clip_grad_norm(100.0f) == Approx(std::sqrt(13.0f)));
  CHECK(net.parameters()[0]->grad(0, 0) == 1.0f);
  CHECK(net.clip_grad_norm(1.0f) == Approx(std::sqrt(13.0f)));
  double sum_sq = 0;
  for (auto* p : net.parameters()) sum_sq += p->grad.squaredNorm();
  CHECK(std::sqrt(sum_sq) == Approx(1.0));
}

TEST_CASE("backward over the first rows equals backward with zero gradient on the rest", "[nn]") {
  nn::Rng rng(9);
  nn::Mlp net(small_spec(nn::Activation::relu, nn::Activation::identity), 6, rng);
  const nn::Matrix x = testing::random_matrix(6, 3, rng);
  nn::Matrix dy = testing::random_matrix(6, 2, rng);
  dy.bottomRows(2).setZero();
  net.forward(x);
  net.backward(dy);
  std::vector<nn::Matrix> padded;
  for (auto* p : net.parameters()) padded.push_back(p->grad);
  net.forward(x);
  const nn::Matrix dx = net.backward(dy.topRows(4), nn::Gradients::both);
  CHECK(dx.rows() == 4);
  const auto params = net.parameters();
  for (std::size_t i = 0; i < params.size(); ++i) CHECK(params[i]->grad.isApprox(padded[i], 1e-6f));
  CHECK_THROWS_AS(net.backward(testing::random_matrix(7, 2, rng)), std::invalid_argument);
}
