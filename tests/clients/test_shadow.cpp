// Shadow mode: the incumbent drives the plant, and the learner is told each action it
// applied before the step that learns from it.
#include <catch2/catch.hpp>

#include "clients/shadow.h"

using namespace tcrl;

namespace {

// Records the order of calls; proposes action 9 always.
struct RecordingLearner final : clients::Controller {
  std::vector<std::string>* calls;
  explicit RecordingLearner(std::vector<std::string>* log) : calls(log) {}
  envs::EnvAction begin_episode(const std::vector<double>&) override {
    calls->push_back("begin");
    return {9, {}};
  }
  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double, bool terminated, bool truncated) override {
    calls->push_back("step " + std::to_string(static_cast<int>(obs[0])));
    if (terminated || truncated) return std::nullopt;
    return envs::EnvAction{9, {}};
  }
  envs::EnvAction greedy(const std::vector<double>&) override { return {9, {}}; }
  nlohmann::json summary_fields() override { return {{"updates", 0}}; }
  void apply_instead(const envs::EnvAction& action) override { calls->push_back("applied " + std::to_string(action.discrete)); }
};

}  // namespace

TEST_CASE("in shadow mode the incumbent's action drives the plant and is applied before the step that learns it",
          "[shadow]") {
  std::vector<std::string> calls;
  // The incumbent answers the observation's first value: the action differs every step.
  clients::ShadowController shadow(std::make_unique<RecordingLearner>(&calls),
                                   [](const std::vector<double>& obs) { return envs::EnvAction{static_cast<int>(obs[0]), {}}; },
                                   "baseline");
  CHECK(shadow.begin_episode({1.0}).discrete == 1);
  CHECK(shadow.step({2.0}, 0.5, false, false)->discrete == 2);
  CHECK_FALSE(shadow.step({3.0}, 0.5, true, false));  // the episode ended: no action, nothing applied
  CHECK(calls == std::vector<std::string>{"begin", "applied 1", "step 2", "applied 2", "step 3"});
  CHECK(shadow.greedy({4.0}).discrete == 9);  // evaluation acts with what the session learned
  CHECK(shadow.summary_fields()["shadow"] == "baseline");
}

TEST_CASE("shadow mode needs an incumbent and goes with neither a residual nor the baseline alone", "[shadow]") {
  auto shadowing = [](const std::string& env) {
    clients::RunOptions options;
    options.env = env;
    options.shadow = true;
    return options;
  };
  clients::RunOptions cartpole = shadowing("cartpole");
  CHECK_THROWS_WITH(clients::finish_run_options(cartpole), Catch::Contains("no incumbent controller"));
  clients::RunOptions residual = shadowing("cooling");
  residual.residual = true;
  CHECK_THROWS_WITH(clients::finish_run_options(residual), Catch::Contains("--shadow learns from the incumbent"));
  clients::RunOptions cooling = shadowing("cooling");
  CHECK_NOTHROW(clients::finish_run_options(cooling));
}
