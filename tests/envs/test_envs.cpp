#include <catch2/catch.hpp>

#include <fstream>

#include <nlohmann/json.hpp>

#include "envs/cartpole.h"
#include "envs/environment.h"
#include "envs/pendulum.h"

using namespace tcrl;
using nlohmann::json;

namespace {

constexpr double kTolerance = 1e-9;

std::vector<json> golden(const std::string& name) {
  std::ifstream in(std::string(TCRL_GOLDEN_DIR) + "/" + name);
  REQUIRE(in.good());
  std::vector<json> cases;
  for (std::string line; std::getline(in, line);) cases.push_back(json::parse(line));
  REQUIRE(cases.size() >= 5);
  return cases;
}

void check_close(const std::vector<double>& got, const json& expected) {
  REQUIRE(got.size() == expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) CHECK(std::abs(got[i] - expected[i].get<double>()) <= kTolerance);
}

void replay_golden(const std::string& env_name, const std::string& file) {
  for (const json& c : golden(file)) {
    auto env = envs::make_environment(env_name);
    env->set_state(c["initial_state"].get<std::vector<double>>());
    const json& actions = c["actions"];
    for (std::size_t t = 0; t < actions.size(); ++t) {
      envs::EnvAction action;
      if (actions[t].is_number_integer()) {
        action.discrete = actions[t].get<int>();
      } else {
        action.continuous = {actions[t].get<double>()};
      }
      const auto step = env->step(action);
      INFO(file << " start " << c["initial_state"].dump() << " step " << t);
      check_close(env->state(), c["states"][t]);
      check_close(step.obs, c["observations"][t]);
      CHECK(std::abs(step.reward - c["rewards"][t].get<double>()) <= kTolerance);
      CHECK(step.terminated == c["terminated"][t].get<bool>());
      CHECK(step.truncated == c["truncated"][t].get<bool>());
    }
  }
}

}  // namespace

TEST_CASE("cart-pole matches trajectories computed from Gymnasium's equations", "[envs]") {
  replay_golden("cartpole", "cartpole.jsonl");
}

TEST_CASE("pendulum matches trajectories computed from Gymnasium's equations", "[envs]") {
  replay_golden("pendulum", "pendulum.jsonl");
}

TEST_CASE("cart-pole resets inside [-0.05, 0.05] and a seed repeats the start", "[envs]") {
  envs::CartPole a, b;
  const auto s1 = a.reset(42);
  CHECK(b.reset(42) == s1);
  CHECK(a.reset(43) != s1);
  for (int i = 0; i < 200; ++i) {
    for (double v : a.reset()) {
      CHECK(v >= -0.05);
      CHECK(v <= 0.05);
    }
  }
}

TEST_CASE("pendulum resets with theta in [-pi, pi] and speed in [-1, 1]", "[envs]") {
  envs::Pendulum p;
  const auto first = p.reset(7);
  envs::Pendulum q;
  CHECK(q.reset(7) == first);
  for (int i = 0; i < 200; ++i) {
    p.reset();
    CHECK(std::abs(p.state()[0]) <= envs::Pendulum::kPi);
    CHECK(std::abs(p.state()[1]) <= 1.0);
  }
}

TEST_CASE("episodes are truncated at 500 and 200 steps", "[envs]") {
  envs::Pendulum p;
  p.reset(1);
  for (int t = 1; t < 200; ++t) REQUIRE_FALSE(p.step(0.0).truncated);
  CHECK(p.step(0.0).truncated);
  envs::CartPole c;
  c.set_state({0, 0, 0, 0});
  int steps = 0;
  bool truncated = false;
  while (!truncated) truncated = c.step(steps++ % 2).truncated;
  CHECK(steps == 500);
}

TEST_CASE("invalid actions are refused", "[envs]") {
  envs::CartPole c;
  c.reset(1);
  CHECK_THROWS_AS(c.step(2), std::invalid_argument);
  CHECK_THROWS_AS(c.step(-1), std::invalid_argument);
  envs::Pendulum p;
  p.reset(1);
  CHECK_THROWS_AS(p.step(std::nan("")), std::invalid_argument);
  CHECK_THROWS_AS(p.step(INFINITY), std::invalid_argument);
  CHECK(p.elapsed_steps() == 0);
  auto env = envs::make_environment("pendulum");
  CHECK_THROWS_AS(env->set_state({1.0, 2.0, 3.0}), std::invalid_argument);
  CHECK_THROWS_AS(envs::make_environment("mountaincar"), std::invalid_argument);
}

TEST_CASE("angle normalisation follows Python's floor modulo", "[envs]") {
  const double pi = envs::Pendulum::kPi;
  CHECK(envs::Pendulum::angle_normalize(0.0) == Approx(0.0));
  CHECK(envs::Pendulum::angle_normalize(pi + 0.5) == Approx(-pi + 0.5));
  CHECK(envs::Pendulum::angle_normalize(-pi - 0.5) == Approx(pi - 0.5));
  CHECK(envs::Pendulum::angle_normalize(-7.0) == Approx(-7.0 + 2 * pi));
  CHECK(envs::Pendulum::angle_normalize(-pi) == Approx(-pi));
}
