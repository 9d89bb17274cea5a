#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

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

namespace {

// Pushes the cart left, so the pole falls within a few dozen steps; records the rewards and
// episode lengths the agent is given.
class AlwaysLeft final : public clients::Controller {
 public:
  envs::EnvAction begin_episode(const std::vector<double>&) override {
    lengths.push_back(0);
    return {0, {}};
  }
  std::optional<envs::EnvAction> step(const std::vector<double>&, double reward, bool terminated,
                                      bool truncated) override {
    ++lengths.back();
    (terminated ? end_rewards : step_rewards).push_back(reward);
    if (terminated || truncated) return std::nullopt;
    return envs::EnvAction{0, {}};
  }
  envs::EnvAction greedy(const std::vector<double>&) override { return {0, {}}; }
  nlohmann::json summary_fields() override { return nlohmann::json::object(); }

  std::vector<double> step_rewards, end_rewards;
  std::vector<int> lengths;
};

}  // namespace

TEST_CASE("the early-fall reward shapes what the agent sees, not the reported returns", "[train]") {
  clients::RunOptions options;
  options.env = "cartpole";
  options.steps = 300;
  options.eval_episodes = 0;
  options.early_fall_reward = -100.0;
  clients::finish_run_options(options);
  AlwaysLeft agent;
  const auto summary = clients::run_episodes(options, agent, nullptr);
  // Every early fall reached the agent as -100, every other step as the env's 1 ...
  REQUIRE(agent.end_rewards.size() >= 5);
  for (double r : agent.end_rewards) CHECK(r == -100.0);
  for (double r : agent.step_rewards) CHECK(r == 1.0);
  // ... while each reported return is the env's own: the episode's length.
  const auto& returns = summary["returns"];
  REQUIRE(returns.size() == agent.end_rewards.size());
  for (std::size_t i = 0; i < returns.size(); ++i) CHECK(returns[i].get<double>() == agent.lengths[i]);
  CHECK(summary["early_fall_reward"] == -100.0);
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

namespace {

// The rows of a --trace CSV, split at commas (the header first).
std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

}  // namespace

TEST_CASE("the trace file holds every greedy step: the observation acted on, the action and the reward", "[train]") {
  const std::string path = (std::filesystem::temp_directory_path() / "tcrl_test_trace.csv").string();
  clients::RunOptions options;
  options.env = "cooling";
  options.eval_episodes = 2;
  options.trace = path;
  options.baseline = true;
  clients::finish_run_options(options);
  const nlohmann::json summary = clients::run_baseline(options);

  const auto rows = read_csv(path);
  std::filesystem::remove(path);
  REQUIRE(rows.size() > 1);
  // episode, step, 7 observations, the set-point, two valves, the reward
  const std::vector<std::string> header = {"episode", "step", "obs0", "obs1", "obs2", "obs3", "obs4",
                                           "obs5", "obs6", "action", "action0", "action1", "reward"};
  CHECK(rows[0] == header);
  std::vector<double> returns(2, 0.0);
  auto env = envs::make_environment("cooling");
  std::vector<double> obs = env->reset(options.seed + envs::kEvalSeedOffset);
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    REQUIRE(row.size() == header.size());
    const int episode = std::stoi(row[0]);
    REQUIRE((episode == 0 || episode == 1));
    if (r > 1 && std::stoi(row[1]) == 0) obs = env->reset();  // the next evaluation episode
    for (int i = 0; i < 7; ++i) CHECK(std::stod(row[2 + i]) == Approx(obs[i]).margin(1e-6));
    // The rule's own action on that observation, and the reward the env gives for it.
    const envs::EnvAction action = env->baseline_action(obs);
    CHECK(std::stoi(row[9]) == action.discrete);
    const envs::EnvStep step = env->step(action);
    CHECK(std::stod(row[12]) == Approx(step.reward).margin(1e-6));
    returns[episode] += std::stod(row[12]);
    obs = step.obs;
  }
  const auto& eval = summary["eval_returns"];
  REQUIRE(eval.size() == 2);
  CHECK(returns[0] == Approx(eval[0].get<double>()).epsilon(1e-4));
  CHECK(returns[1] == Approx(eval[1].get<double>()).epsilon(1e-4));
}

TEST_CASE("a trace file that cannot be written is refused before any training", "[train]") {
  clients::RunOptions options;
  options.env = "pendulum";
  options.steps = 1000;
  options.trace = "/nonexistent-directory/trace.csv";
  clients::finish_run_options(options);
  int episodes = 0;
  CHECK_THROWS_WITH(clients::train(options, {}, [&](const nlohmann::json&, double) { ++episodes; }),
                    Catch::Contains("--trace /nonexistent-directory/trace.csv: cannot write the file"));
  CHECK(episodes == 0);

  clients::RunOptions no_evaluation;
  no_evaluation.env = "pendulum";
  no_evaluation.eval_episodes = 0;
  no_evaluation.trace = "trace.csv";
  CHECK_THROWS_WITH(clients::finish_run_options(no_evaluation), Catch::Contains("--eval-episodes is 0"));
}
