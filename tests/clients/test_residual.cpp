#include <catch2/catch.hpp>

#include "agents/config_fields.h"
#include "clients/residual.h"
#include "clients/train/train_loop.h"
#include "envs/cooling_rule.h"

using namespace tcrl;

namespace {

// The cooling plant's rule tuned on training seeds 1-20 (bench/results/cooling_rules.json).
const std::vector<double> kTunedCoolingRule = {23.8462, 0.167,   13.731, 13.9087, 8.2124,
                                               2.8784,  13.3577, 0.0426, 13.9505};

clients::RunOptions residual_options(std::string env) {
  clients::RunOptions options;
  options.env = std::move(env);
  options.residual = true;
  options.rule = kTunedCoolingRule;
  options.eval_episodes = 2;
  return options;
}

// A learner that never moves the incumbent, and remembers what it was shown.
class StandStill final : public clients::Controller {
 public:
  explicit StandStill(envs::EnvAction zero) : zero_(std::move(zero)) {}
  envs::EnvAction begin_episode(const std::vector<double>& obs) override { return greedy(obs); }
  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double, bool terminated, bool truncated) override {
    if (terminated || truncated) return std::nullopt;
    return greedy(obs);
  }
  envs::EnvAction greedy(const std::vector<double>& obs) override {
    seen.push_back(obs);
    return zero_;
  }
  nlohmann::json summary_fields() override { return nlohmann::json::object(); }
  std::vector<std::vector<double>> seen;

 private:
  envs::EnvAction zero_;
};

}  // namespace

TEST_CASE("a residual space shows the agent the incumbent's action and moves it inside the env's bounds", "[residual]") {
  const clients::ResidualSpace hybrid(envs::make_environment("cooling")->spec());
  const envs::EnvSpec& agent = hybrid.agent_spec();
  CHECK(agent.obs_dim == 7 + 1 + 2);
  CHECK(agent.n_actions == 3);  // one set-point colder, the incumbent's, one warmer
  CHECK(agent.low == std::vector<double>{-1.0, -1.0});
  CHECK(agent.high == std::vector<double>{1.0, 1.0});

  const envs::EnvAction incumbent{4, {0.5, -0.9}};
  CHECK(hybrid.agent_obs({1, 2, 3, 4, 5, 6, 7}, incumbent) == std::vector<double>{1, 2, 3, 4, 5, 6, 7, 4, 0.5, -0.9});
  const envs::EnvAction unmoved = hybrid.plant_action(incumbent, {1, {0.0, 0.0}});
  CHECK(unmoved.discrete == 4);
  CHECK(unmoved.continuous == incumbent.continuous);
  const envs::EnvAction moved = hybrid.plant_action(incumbent, {0, {0.25, -0.5}});
  CHECK(moved.discrete == 3);
  CHECK(moved.continuous[0] == Approx(0.75));
  CHECK(moved.continuous[1] == -1.0);  // clamped to the valve's bound
  CHECK(hybrid.plant_action(incumbent, {2, {1.0, 0.0}}).discrete == 4);  // no set-point beyond the last
  CHECK(hybrid.plant_action({0, {0.0, 0.0}}, {0, {0.0, 0.0}}).discrete == 0);

  const clients::ResidualSpace valves(envs::make_environment("cooling-valves")->spec());
  CHECK(valves.agent_spec().n_actions == 0);
  CHECK(valves.agent_spec().obs_dim == 7 + 2);
  const clients::ResidualSpace stages(envs::make_environment("heating-stage")->spec());
  CHECK(stages.agent_spec().n_actions == 3);
  CHECK(stages.agent_spec().low.empty());
  CHECK(stages.plant_action({3, {}}, {2, {}}).discrete == 3);
}

TEST_CASE("a residual that never moves runs exactly the incumbent's days, and the learner sees its actions", "[residual]") {
  clients::RunOptions options = residual_options("cooling");
  options.steps = 300;
  clients::finish_run_options(options);
  auto learner = std::make_unique<StandStill>(envs::EnvAction{1, {0.0, 0.0}});
  StandStill& seen = *learner;
  const auto controller = clients::with_residual(options, std::move(learner));
  const nlohmann::json residual = clients::run_episodes(options, *controller, nullptr);

  clients::RunOptions rule = options;
  rule.residual = false;
  rule.baseline = true;
  const nlohmann::json baseline = clients::run_baseline(rule);
  REQUIRE(residual["eval_returns"].size() == 2);
  CHECK(residual["eval_returns"] == baseline["eval_returns"]);
  CHECK(residual["eval_totals"] == baseline["eval_totals"]);
  CHECK(residual["residual"] == true);
  CHECK(residual["incumbent"] == "rule");
  CHECK(baseline["controller"] == "rule");

  const auto cooling_rule = envs::CoolingRule::from_vector(kTunedCoolingRule);
  REQUIRE(seen.seen.size() > 300);
  for (const auto& obs : seen.seen) {
    REQUIRE(obs.size() == 10);
    const auto action = cooling_rule.act({obs.begin(), obs.begin() + 7});
    CHECK(obs[7] == action.setpoint);
    CHECK(obs[8] == action.valve[0]);
    CHECK(obs[9] == action.valve[1]);
  }
}

TEST_CASE("declared observation ranges are extended by the incumbent's action's ranges", "[residual]") {
  clients::RunOptions options = residual_options("cooling");
  options.algo = "tc-hybrid";
  options.preset = "tcrl";  // declares the plant's 7 signals' ranges
  options.steps = 1200;
  clients::finish_run_options(options);
  const agents::Settings settings = clients::load_settings(options);
  // then the set-point's choice 0..4 and both valves' [-1, 1]
  CHECK(std::get<std::vector<double>>(settings.at("obs_low")) ==
        std::vector<double>{18.0, 18.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, -1.0, -1.0});
  CHECK(std::get<std::vector<double>>(settings.at("obs_high")) ==
        std::vector<double>{27.0, 27.0, 60.0, 45.0, 0.5, 1.0, 1.0, 4.0, 1.0, 1.0});
  const nlohmann::json run = clients::train(options, settings, nullptr);
  CHECK(run["steps"].get<int>() == 1200);

  clients::RunOptions heating = residual_options("heating-modulating");
  heating.rule.clear();
  heating.preset = "tcrl";
  heating.algo = "tc-ddpg";
  clients::finish_run_options(heating);
  CHECK(std::get<std::vector<double>>(clients::load_settings(heating).at("obs_low")).size() == 10);

  clients::RunOptions own = residual_options("cooling");
  own.algo = "tc-hybrid";
  own.set = {"obs_scaling=range", "obs_low=0,0,0,0,0,0,0,0,0,0", "obs_high=1,1,1,1,1,1,1,1,1,1"};
  clients::finish_run_options(own);
  CHECK(agents::to_numbers("obs_low", clients::load_settings(own).at("obs_low")).size() == 10);  // already the agent's
  own.set = {"obs_scaling=range", "obs_low=18,18,0,0,0,-1,-1", "obs_high=27,27,60,45,0.5,1,1"};
  CHECK(agents::to_numbers("obs_high", clients::load_settings(own).at("obs_high")) ==
        std::vector<double>{27.0, 27.0, 60.0, 45.0, 0.5, 1.0, 1.0, 4.0, 1.0, 1.0});  // a list given as text
}

TEST_CASE("residual and rule options are refused where they cannot apply, with the reason", "[residual]") {
  clients::RunOptions cartpole;
  cartpole.env = "cartpole";
  cartpole.residual = true;
  CHECK_THROWS_WITH(clients::finish_run_options(cartpole), Catch::Contains("cartpole has no incumbent controller"));

  clients::RunOptions alone = residual_options("cooling");
  alone.residual = false;
  CHECK_THROWS_WITH(clients::finish_run_options(alone), Catch::Contains("--rule sets the incumbent of --residual"));

  clients::RunOptions both = residual_options("cooling");
  both.baseline = true;
  CHECK_THROWS_WITH(clients::finish_run_options(both), Catch::Contains("choose one"));

  clients::RunOptions short_rule = residual_options("cooling");
  short_rule.rule = {23.0, 1.0};
  CHECK_THROWS_WITH(clients::finish_run_options(short_rule), Catch::Contains("a cooling rule has 9 parameters, got 2"));

  clients::RunOptions heating_without_rule = residual_options("heating");
  heating_without_rule.rule.clear();
  CHECK_NOTHROW(clients::finish_run_options(heating_without_rule));  // the simple thermostat is the incumbent

  clients::RunOptions listing = residual_options("cooling-setpoint");
  listing.algo = "tc-dqn";
  listing.show_config = true;
  CHECK_NOTHROW(clients::finish_run_options(listing));  // the settings are listed whatever the env
}

TEST_CASE("TC-hybrid on the tuned cooling rule beats the rule within 50 000 steps", "[learning][residual]") {
  clients::RunOptions options = residual_options("cooling");
  options.algo = "tc-hybrid";
  options.preset = "building-15min";
  options.steps = 50000;
  options.eval_episodes = 5;
  options.seed = 2;
  clients::finish_run_options(options);
  const nlohmann::json learned = clients::train(options, clients::load_settings(options), nullptr);
  clients::RunOptions rule = options;
  rule.residual = false;
  rule.baseline = true;
  const nlohmann::json incumbent = clients::run_baseline(rule);
  INFO("learned " << learned["eval_mean_return"] << ", rule " << incumbent["eval_mean_return"]);
  // by more than half a euro a day (about 1 % of the rule's cost)
  CHECK(learned["eval_mean_return"].get<double>() > incumbent["eval_mean_return"].get<double>() + 0.5);
}
