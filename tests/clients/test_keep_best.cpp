// --keep-best: the runner validates when due and evaluates with the best validated policy;
// tcrl-train's agent keeps a true copy of its acting nets and input scaling.
#include <catch2/catch.hpp>

#include "clients/episode_runner.h"
#include "clients/train/train_loop.h"

using namespace tcrl;

namespace {

// Falls at once in training; greedily, only `good_version` (the version of the training
// episode just run; -1: every version) balances the pole.
class Versioned final : public clients::Controller {
 public:
  explicit Versioned(int good_version) : good_version_(good_version) {}
  envs::EnvAction begin_episode(const std::vector<double>&) override {
    ++version_;
    return {0, {}};
  }
  std::optional<envs::EnvAction> step(const std::vector<double>&, double, bool terminated, bool truncated) override {
    if (terminated || truncated) return std::nullopt;
    return envs::EnvAction{0, {}};
  }
  envs::EnvAction greedy(const std::vector<double>& obs) override {
    const int version = acting_kept_ ? kept_ : version_;
    if (good_version_ >= 0 && version != good_version_) return {0, {}};
    return {obs[2] + 0.5 * obs[3] > 0.0 ? 1 : 0, {}};  // push the way the pole falls
  }
  nlohmann::json summary_fields() override { return nlohmann::json::object(); }
  void keep_greedy() override { kept_ = version_; }
  void act_with_kept() override { acting_kept_ = true; }

 private:
  int good_version_;
  int version_ = 0;
  int kept_ = -1;
  bool acting_kept_ = false;
};

clients::RunOptions cartpole(std::int64_t steps, int keep_best_every) {
  clients::RunOptions options;
  options.env = "cartpole";
  options.algo = "tc-dqn";
  options.seed = 7;
  options.steps = steps;
  options.eval_episodes = 3;
  options.keep_best_every = keep_best_every;
  options.validation_episodes = 2;
  clients::finish_run_options(options);
  return options;
}

}  // namespace

TEST_CASE("keep-best validates every N training episodes and evaluates with the best policy", "[train][keep-best]") {
  std::vector<nlohmann::json> lines;
  Versioned good_at_5(5);
  const auto kept = clients::run_episodes(cartpole(300, 1), good_at_5,
                                          [&](const nlohmann::json& line, double) { lines.push_back(line); });
  REQUIRE(lines.size() > 10);
  for (const auto& line : lines) CHECK(line.contains("validation_return"));
  CHECK(lines[4]["validation_return"].get<double>() > 10.0 * lines[3]["validation_return"].get<double>());
  REQUIRE(kept["kept_best"].is_object());
  CHECK(kept["kept_best"]["episode"] == 5);
  CHECK(kept["kept_best"]["step"] == lines[4]["step"]);
  CHECK(kept["kept_best"]["validation_return"] == lines[4]["validation_return"]);
  // one validation per episode, and one of the policy after the last, unfinished, episode
  CHECK(kept["kept_best"]["validations"] == static_cast<int>(lines.size()) + 1);

  Versioned always_good(-1);
  const auto good = clients::run_episodes(cartpole(300, 0), always_good, nullptr);
  Versioned good_at_5_not_kept(5);
  const auto final_policy = clients::run_episodes(cartpole(300, 0), good_at_5_not_kept, nullptr);
  CHECK(kept["eval_returns"] == good["eval_returns"]);
  CHECK(final_policy["eval_returns"] != good["eval_returns"]);
  CHECK(final_policy["kept_best"].is_null());

  lines.clear();
  Versioned every_third(5);
  const auto sparse = clients::run_episodes(cartpole(300, 3), every_third,
                                            [&](const nlohmann::json& line, double) { lines.push_back(line); });
  for (const auto& line : lines) CHECK(line.contains("validation_return") == (line["episode"].get<int>() % 3 == 0));
  CHECK(sparse["eval_returns"] == final_policy["eval_returns"]);  // episode 5 was never validated
}

namespace {

// Keeps the best itself, as a server session does: records the validation episodes it is
// given (their rounds and the rewards stepped), and never learns from them.
class SelfValidating final : public clients::Controller {
 public:
  envs::EnvAction begin_episode(const std::vector<double>&) override {
    if (round_) rounds.push_back(*round_);
    return {0, {}};
  }
  std::optional<envs::EnvAction> step(const std::vector<double>&, double reward, bool terminated, bool truncated) override {
    if (round_) validation_reward += reward;
    else ++training_steps;
    if (terminated || truncated) return std::nullopt;
    return envs::EnvAction{0, {}};
  }
  envs::EnvAction greedy(const std::vector<double>&) override { return {0, {}}; }
  nlohmann::json summary_fields() override { return nlohmann::json::object(); }
  bool validates_itself() const override { return true; }
  void set_validation(std::optional<int> round) override { round_ = round; }
  void keep_greedy() override { FAIL("a controller that validates itself keeps by itself"); }
  void act_with_kept() override { acting_kept = true; }

  std::vector<int> rounds;
  double validation_reward = 0.0;
  std::int64_t training_steps = 0;
  bool acting_kept = false;

 private:
  std::optional<int> round_;
};

}  // namespace

TEST_CASE("a controller that keeps the best itself validates in episodes of its rounds", "[train][keep-best]") {
  SelfValidating controller;
  std::vector<nlohmann::json> lines;
  const auto summary = clients::run_episodes(cartpole(200, 4), controller,
                                             [&](const nlohmann::json& line, double) { lines.push_back(line); });
  const std::size_t validations = lines.size() / 4 + 1;  // every 4th episode, and the final policy
  CHECK(controller.rounds == std::vector<int>(2 * validations, 2));
  CHECK(controller.training_steps == 200);
  double reported = 0.0;  // the rounds on the episode lines; the final one is on none
  for (const auto& line : lines) reported += line.value("validation_return", 0.0) * 2;
  CHECK(summary["kept_best"]["validations"] == static_cast<int>(validations));
  CHECK(controller.validation_reward > reported);  // the env's rewards, summed as reported, and the final round's
  CHECK(controller.acting_kept);
  CHECK(summary["kept_best"].is_object());
}

TEST_CASE("the kept policy acts exactly as the run stopped where it was kept", "[train][keep-best]") {
  // Through an in-process agent, running input scaling and a residual learner too: the
  // evaluation with the kept copy equals that of a run whose budget ends at the kept step.
  struct Case {
    const char* env;
    const char* algo;
    std::int64_t steps;
    bool residual;
  };
  for (const Case c : {Case{"cartpole", "tc-dqn", 3000, false}, Case{"heating", "tc-hybrid", 2400, true}}) {
    INFO(c.env);
    clients::RunOptions options;
    options.env = c.env;
    options.algo = c.algo;
    options.seed = 3;
    options.steps = c.steps;
    options.eval_episodes = 2;
    options.residual = c.residual;
    if (c.residual) options.preset = "building-15min";
    options.keep_best_every = 2;
    options.validation_episodes = 2;
    clients::finish_run_options(options);
    const agents::Settings settings = clients::load_settings(options);
    const auto kept = clients::train(options, settings, nullptr);
    REQUIRE(kept["kept_best"].is_object());
    const std::int64_t kept_step = kept["kept_best"]["step"].get<std::int64_t>();
    REQUIRE(kept_step < c.steps);  // not the final policy, or the check below shows nothing

    clients::RunOptions stopped = options;
    stopped.steps = kept_step;
    stopped.keep_best_every = 0;
    const auto at_kept_step = clients::train(stopped, settings, nullptr);
    CHECK(kept["eval_returns"] == at_kept_step["eval_returns"]);
    CHECK(kept["returns"].size() > at_kept_step["returns"].size());
    clients::RunOptions unkept = options;
    unkept.keep_best_every = 0;
    CHECK(clients::train(unkept, settings, nullptr)["eval_returns"] != kept["eval_returns"]);  // learning moved on
  }
}
