#include <catch2/catch.hpp>

#include "clients/train/train_loop.h"

using namespace tcrl;

namespace {

nlohmann::json run(std::string env, std::string algo, std::uint64_t seed, std::int64_t steps,
                   agents::Settings settings = {}, std::optional<double> early_fall_reward = {}) {
  clients::RunOptions options;
  options.env = std::move(env);
  options.algo = std::move(algo);
  options.seed = seed;
  options.steps = steps;
  options.eval_episodes = 2;
  options.early_fall_reward = early_fall_reward;
  clients::finish_run_options(options);
  return clients::train(options, settings, nullptr);
}

}  // namespace

TEST_CASE("the same seed gives identical returns and another seed differs", "[train][determinism]") {
  for (auto [env, algo] : {std::pair{"cartpole", "tc-dqn"}, std::pair{"pendulum", "tc-ddpg"}}) {
    INFO(env << " " << algo);
    const auto a = run(env, algo, 3, 2500);
    const auto b = run(env, algo, 3, 2500);
    const auto c = run(env, algo, 4, 2500);
    REQUIRE(a["returns"].size() >= 5);
    CHECK(a["returns"] == b["returns"]);
    CHECK(a["eval_returns"] == b["eval_returns"]);
    CHECK(a["returns"] != c["returns"]);
  }
}

TEST_CASE("the summary carries the fields of DESIGN.md", "[train]") {
  const auto s = run("cartpole", "dqn", 1, 1500);
  for (const char* key : {"env", "algo", "seed", "steps", "episodes", "wall_s", "env_steps_per_s",
                          "updates", "solved", "solved_at_step", "returns", "final_mean_return",
                          "eval_returns", "eval_mean_return", "gym_solved", "target_updates",
                          "skipped_target_updates", "config"}) {
    CHECK(s.contains(key));
  }
  CHECK(s["steps"] == 1500);
  CHECK(s["updates"] == 501);  // learning_starts 1000: one step per env step from step 1000
  CHECK(s["eval_returns"].size() == 2);
  CHECK(s["config"]["target_every"] == "100");
}

TEST_CASE("the early-fall reward shapes what the agent sees, not the reported returns", "[train]") {
  const auto shaped = run("cartpole", "tc-dqn", 2, 1500, {}, -100.0);
  const auto plain = run("cartpole", "tc-dqn", 2, 1500);
  // Both start identically; every reported return is an episode length (1 per step).
  double total = 0;
  for (const auto& r : shaped["returns"]) total += r.get<double>();
  CHECK(total <= 1500);
  CHECK(shaped["returns"][0] == plain["returns"][0]);
  for (const auto& r : shaped["returns"]) CHECK(r.get<double>() >= 8);
  CHECK(shaped["early_fall_reward"] == -100.0);
}

TEST_CASE("with step_rewards each episode line lists the rewards that make its return", "[train]") {
  clients::RunOptions options;
  options.env = "pendulum";
  options.steps = 600;
  options.eval_episodes = 0;
  options.step_rewards = true;
  clients::finish_run_options(options);
  int episodes = 0;
  clients::train(options, {}, [&](const nlohmann::json& line, double) {
    ++episodes;
    REQUIRE(line["rewards"].size() == 200);
    double total = 0;
    for (const auto& r : line["rewards"]) total += r.get<double>();
    CHECK(total == Approx(line["return"].get<double>()));
  });
  CHECK(episodes == 3);
}

TEST_CASE("bad settings and mismatched algorithms are refused before training", "[train]") {
  CHECK_THROWS_AS(run("cartpole", "tc-dqn", 1, 100, {{"batch", -3.0}}), agents::ConfigError);
  CHECK_THROWS_AS(run("cartpole", "ddpg", 1, 100), std::invalid_argument);
  CHECK_THROWS_AS(run("pendulum", "ddpg", 1, 100, {}, -100.0), std::invalid_argument);
}

// Learning: fixed seeds, the budgets.
TEST_CASE("TC-DQN solves cart-pole within 50 000 steps", "[learning]") {
  const auto s = run("cartpole", "tc-dqn", 3, 50000);
  CHECK(s["solved"] == true);
  CHECK(s["solved_at_step"].get<std::int64_t>() <= 50000);
}

TEST_CASE("DQN solves cart-pole within 50 000 steps on at least 3 of 5 seeds", "[learning]") {
  // DQN solved 27/30 tuning seeds (RESULTS.md), so one seed fails about one run in ten
  // once a machine's float rounding (AVX2 against AVX-512, another -O) changes its
  // trajectory; 3 of 5 fails well under one in a hundred.
  int solved = 0;
  for (std::uint64_t seed = 5; seed < 10; ++seed) {
    const auto s = run("cartpole", "dqn", seed, 50000);
    INFO("seed " << seed << " solved " << s["solved"]);
    if (s["solved"] == true) ++solved;
  }
  CHECK(solved >= 3);
}

TEST_CASE("TC-DDPG reaches a last-10 mean of -250 on pendulum within 15 000 steps", "[learning]") {
  const auto s = run("pendulum", "tc-ddpg", 1, 15000);
  CHECK(s["final_mean_return"].get<double>() >= -250.0);
}

TEST_CASE("DDPG reaches a last-10 mean of -250 on pendulum within 15 000 steps", "[learning]") {
  const auto s = run("pendulum", "ddpg", 3, 15000);
  CHECK(s["final_mean_return"].get<double>() >= -250.0);
}
