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

namespace {

// A hybrid space: four choices and two actions in [0, 1].
envs::EnvSpec hybrid_spec() {
  envs::EnvSpec spec;
  spec.n_actions = 4;
  spec.low = {0.0, 0.0};
  spec.high = {1.0, 1.0};
  return spec;
}

// Proposes choice 3 and (0.25, 0.75); counts the actions it was told the plant received.
struct CountingLearner final : clients::Controller {
  int applied = 0;
  std::vector<envs::EnvAction> told;
  envs::EnvAction begin_episode(const std::vector<double>&) override { return {3, {0.25, 0.75}}; }
  std::optional<envs::EnvAction> step(const std::vector<double>&, double, bool terminated, bool truncated) override {
    if (terminated || truncated) return std::nullopt;
    return envs::EnvAction{3, {0.25, 0.75}};
  }
  envs::EnvAction greedy(const std::vector<double>&) override { return {3, {0.25, 0.75}}; }
  nlohmann::json summary_fields() override { return nlohmann::json::object(); }
  void apply_instead(const envs::EnvAction& action) override { told.push_back(action); }
};

}  // namespace

TEST_CASE("identification: the perturbed incumbent drives the first steps, then the session acts", "[shadow]") {
  auto learner = std::make_unique<CountingLearner>();
  CountingLearner& seen = *learner;
  // The incumbent always chooses 1 and (0.5, 0.99): a perturbation may push the second past its high.
  clients::ShadowController identifying(std::move(learner),
                                        [](const std::vector<double>&) { return envs::EnvAction{1, {0.5, 0.99}}; },
                                        "rule", clients::Identification{400, 0.2, 7}, hybrid_spec());
  std::vector<envs::EnvAction> plant;
  plant.push_back(identifying.begin_episode({0.0}));
  for (int t = 1; t < 400; ++t) plant.push_back(*identifying.step({0.0}, 0.0, false, false));
  // A validation episode between does not count: the session acts in it.
  identifying.set_validation(1);
  CHECK(identifying.begin_episode({0.0}).discrete == 3);
  CHECK(identifying.step({0.0}, 0.0, false, false)->discrete == 3);
  identifying.set_validation(std::nullopt);
  const envs::EnvAction handed_over = *identifying.step({0.0}, 0.0, false, false);  // training step 401
  CHECK(handed_over.discrete == 3);
  CHECK(handed_over.continuous == std::vector<double>{0.25, 0.75});
  REQUIRE(seen.told.size() == 400);  // the session heard of every action the incumbent's side applied
  int other_choice = 0;
  double largest_shift = 0.0;
  for (std::size_t i = 0; i < plant.size(); ++i) {
    CHECK(plant[i].discrete == seen.told[i].discrete);
    CHECK(plant[i].continuous == seen.told[i].continuous);
    other_choice += plant[i].discrete != 1 ? 1 : 0;
    for (double a : plant[i].continuous) CHECK((a >= 0.0 && a <= 1.0));  // clipped to the range
    largest_shift = std::max(largest_shift, std::abs(plant[i].continuous[0] - 0.5));
  }
  // Moved with probability 0.2, to a neighbour of choice 1: 0 or 2, never 3 (80 expected).
  CHECK(other_choice > 50);
  CHECK(other_choice < 110);
  for (const envs::EnvAction& a : plant) CHECK((a.discrete >= 0 && a.discrete <= 2));
  CHECK(largest_shift <= 0.2 + 1e-12);
  CHECK(largest_shift > 0.15);
  const nlohmann::json summary = identifying.summary_fields();
  CHECK(summary["identified_by"] == "rule");
  CHECK(summary["identification"]["steps"] == 400);
  CHECK(summary["identification"]["perturbed"] == 400);  // every step moves the continuous actions
}

TEST_CASE("identification with no perturbation applies the incumbent as it is", "[shadow]") {
  auto learner = std::make_unique<CountingLearner>();
  clients::ShadowController identifying(std::move(learner),
                                        [](const std::vector<double>&) { return envs::EnvAction{1, {0.5, 0.5}}; },
                                        "rule", clients::Identification{3, 0.0, 7}, hybrid_spec());
  CHECK(identifying.begin_episode({0.0}).continuous == std::vector<double>{0.5, 0.5});
  CHECK(identifying.step({0.0}, 0.0, false, false)->discrete == 1);
  CHECK(identifying.step({0.0}, 0.0, false, false)->discrete == 1);
  CHECK(identifying.step({0.0}, 0.0, false, false)->discrete == 3);
  CHECK(identifying.summary_fields()["identification"]["perturbed"] == 0);
}

TEST_CASE("identification needs an incumbent and goes with none of shadow, residual and the baseline", "[shadow]") {
  auto identifying = [](const std::string& env) {
    clients::RunOptions options;
    options.env = env;
    options.identify_steps = 96;
    return options;
  };
  clients::RunOptions cartpole = identifying("cartpole");
  CHECK_THROWS_WITH(clients::finish_run_options(cartpole), Catch::Contains("no incumbent controller"));
  for (auto with : {&clients::RunOptions::shadow, &clients::RunOptions::residual, &clients::RunOptions::baseline}) {
    clients::RunOptions both = identifying("cooling");
    both.*with = true;
    CHECK_THROWS_WITH(clients::finish_run_options(both), Catch::Contains("--identify hands the plant"));
  }
  clients::RunOptions perturbed_alone;
  perturbed_alone.env = "cooling";
  perturbed_alone.identify_perturbation = 0.2;
  CHECK_THROWS_WITH(clients::finish_run_options(perturbed_alone), Catch::Contains("--identify is not given"));
  clients::RunOptions cooling = identifying("cooling");
  cooling.rule = {23.8462, 0.167, 13.731, 13.9087, 8.2124, 2.8784, 13.3577, 0.0426, 13.9505};
  CHECK_NOTHROW(clients::finish_run_options(cooling));
  const auto controller = clients::with_shadow(cooling, clients::make_environment(cooling)->spec(),
                                               std::make_unique<CountingLearner>());
  CHECK(controller->summary_fields()["identified_by"] == "rule");
}

namespace {

// A planner that records the incumbent's actions it is told before each act.
struct PlannerSeeingIncumbent final : clients::Controller {
  std::vector<std::optional<envs::EnvAction>> told;
  std::optional<envs::EnvAction> last;
  envs::EnvAction begin_episode(const std::vector<double>&) override { return act(); }
  std::optional<envs::EnvAction> step(const std::vector<double>&, double, bool terminated, bool truncated) override {
    if (terminated || truncated) return std::nullopt;
    return act();
  }
  envs::EnvAction greedy(const std::vector<double>&) override { return act(); }
  nlohmann::json summary_fields() override { return nlohmann::json::object(); }
  void see_ahead(clients::Lookahead ahead) override { last = std::move(ahead.incumbent); }
  bool looks_ahead() const override { return true; }
  envs::EnvAction act() {
    told.push_back(last);
    return {0, {0.0, 0.0}};
  }
};

}  // namespace

TEST_CASE("the incumbent candidate option tells a planner the incumbent's action before every act, needs mpc, "
          "and is the heat pump's default",
          "[shadow]") {
  clients::RunOptions options;
  options.env = "cooling";
  options.algo = "mpc";
  options.incumbent_candidate = true;
  options.steps = 30;
  options.eval_episodes = 1;
  CHECK_NOTHROW(clients::finish_run_options(options));
  PlannerSeeingIncumbent planner;
  clients::run_episodes(options, planner, {});
  REQUIRE(planner.told.size() > 30);  // the training acts and the evaluation day's
  for (const auto& incumbent : planner.told) CHECK(incumbent.has_value());
  // Without the option, none is told.
  clients::RunOptions without = options;
  without.incumbent_candidate = false;
  PlannerSeeingIncumbent alone;
  clients::run_episodes(without, alone, {});
  for (const auto& incumbent : alone.told) CHECK_FALSE(incumbent.has_value());
  // Refused: for an algorithm that does not plan, beside --residual, and where there is no incumbent.
  clients::RunOptions dqn = options;
  dqn.algo = "tc-hybrid";
  CHECK_THROWS_WITH(clients::finish_run_options(dqn), Catch::Contains("does not plan"));
  clients::RunOptions residual = options;
  residual.residual = true;
  CHECK_THROWS_WITH(clients::finish_run_options(residual), Catch::Contains("--incumbent-candidate goes with neither"));
  clients::RunOptions cartpole = options;
  cartpole.env = "cartpole";
  CHECK_THROWS(clients::finish_run_options(cartpole));
  // The heat pump's mpc weighs it unless told not to; the cooling plant's does not.
  auto mpc_on = [](const std::string& env, bool off) {
    clients::RunOptions o;
    o.env = env;
    o.algo = "mpc";
    o.preset = "building-15min";
    o.no_incumbent_candidate = off;
    clients::finish_run_options(o);
    return o.incumbent_candidate;
  };
  CHECK(mpc_on("heating", false));
  CHECK_FALSE(mpc_on("heating", true));
  CHECK_FALSE(mpc_on("cooling", false));
  clients::RunOptions both = options;
  both.no_incumbent_candidate = true;
  CHECK_THROWS_WITH(clients::finish_run_options(both), Catch::Contains("choose one"));
}
