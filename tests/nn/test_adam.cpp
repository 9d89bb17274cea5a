#include <catch2/catch.hpp>

#include <cmath>

#include "nn/adam.h"

using namespace tcrl;

TEST_CASE("Adam's first two steps match a hand computation", "[nn][adam]") {
  nn::Rng rng(1);
  nn::Mlp net({1, {}, 1}, 1, rng);  // one weight, one bias
  nn::Parameter& w = *net.parameters()[0];
  nn::Parameter& b = *net.parameters()[1];
  w.value(0, 0) = 1.0f;
  b.value(0, 0) = -2.0f;
  nn::Adam adam({0.1f, 0.9f, 0.999f, 1e-8f});

  // step 1, g = 0.5: m = 0.05, v = 0.00025, m_hat = 0.5, v_hat = 0.25 -> p -= 0.1 * 0.5 / 0.5
  w.grad(0, 0) = 0.5f;
  b.grad(0, 0) = -0.2f;
  adam.step(net);
  CHECK(adam.steps() == 1);
  CHECK(w.value(0, 0) == Approx(0.9).epsilon(1e-6));
  CHECK(b.value(0, 0) == Approx(-1.9).epsilon(1e-6));  // sign(g) * lr on the first step

  // step 2, g = 1.5: m = 0.9*0.05 + 0.1*1.5 = 0.195, v = 0.999*0.00025 + 0.001*2.25 = 0.00249975
  // m_hat = 0.195 / 0.19, v_hat = 0.00249975 / 0.001999
  w.grad(0, 0) = 1.5f;
  b.grad(0, 0) = -0.2f;
  adam.step(net);
  CHECK(adam.steps() == 2);
  const double m_hat = 0.195 / 0.19;
  const double v_hat = 0.00249975 / (1 - 0.999 * 0.999);
  CHECK(w.value(0, 0) == Approx(0.9 - 0.1 * m_hat / (std::sqrt(v_hat) + 1e-8)).epsilon(1e-5));
  CHECK(b.value(0, 0) == Approx(-1.8).epsilon(1e-5));  // a constant gradient moves by lr
}

TEST_CASE("Adam advances its step counter once per step for all parameters", "[nn][adam]") {
  nn::Rng rng(2);
  nn::Mlp net({2, {3, 3}, 1}, 1, rng);  // six tensors
  std::vector<nn::Matrix> before;
  for (auto* p : net.parameters()) {
    p->grad.setConstant(0.5f);
    before.push_back(p->value);
  }
  nn::Adam adam({0.01f});
  adam.step(net);
  CHECK(adam.steps() == 1);
  // With the bias correction of step 1, every element moves by exactly lr against its
  // gradient's sign, in every tensor. A per-tensor counter would shrink later tensors' steps.
  auto params = net.parameters();
  for (std::size_t i = 0; i < params.size(); ++i) {
    const nn::Matrix moved = before[i] - params[i]->value;
    CHECK(moved.minCoeff() == Approx(0.01f).epsilon(1e-4));
    CHECK(moved.maxCoeff() == Approx(0.01f).epsilon(1e-4));
  }
}

TEST_CASE("Adam refuses, changing nothing, a gradient that is NaN or whose square overflows", "[nn][adam]") {
  for (const float bad : {std::nanf(""), 1e19f, -1e30f}) {
    INFO(bad);
    nn::Rng rng(3);
    nn::Mlp net({2, {3}, 1}, 1, rng);
    for (auto* p : net.parameters()) p->grad.setConstant(0.5f);
    net.parameters().back()->grad(0, 0) = bad;
    std::vector<nn::Matrix> before;
    for (auto* p : net.parameters()) before.push_back(p->value);
    nn::Adam adam({1.0f});
    CHECK_FALSE(adam.step(net));
    CHECK(adam.steps() == 0);
    auto params = net.parameters();
    for (std::size_t i = 0; i < params.size(); ++i) {
      CHECK(params[i]->value == before[i]);
      CHECK(params[i]->adam_v.isZero());
    }
  }
  // The largest gradient it takes still gives finite weights.
  nn::Rng rng(4);
  nn::Mlp net({2, {3}, 1}, 1, rng);
  for (auto* p : net.parameters()) p->grad.setConstant(nn::Adam::kMaxGradient);
  nn::Adam adam({1.0f});
  CHECK(adam.step(net));
  CHECK(adam.step(net));
  CHECK(net.weights_finite());
}
