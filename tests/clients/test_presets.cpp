#include <catch2/catch.hpp>

#include "agents/agent_factory.h"
#include "agents/session_presets.h"
#include "clients/presets.h"
#include "clients/run_options.h"
#include "envs/heating.h"

using namespace tcrl;
using Catch::Matchers::Contains;

TEST_CASE("every option the paper preset needs exists and is validated", "[presets]") {
  const clients::Preset paper = clients::preset("paper", "cartpole", "tc-dqn");
  for (const std::string algo : {"dqn", "tc-dqn"}) {
    INFO(algo);
    std::map<std::string, std::string> effective;
    for (const auto& f : agents::describe_config(algo, paper.settings)) effective[f.name] = f.value;
    CHECK(effective.at("hidden") == "24,24");
    CHECK(effective.at("replay_capacity") == "2000");
    CHECK(effective.at("eps_schedule") == "exponential");
    CHECK(effective.at("eps_decay") == "0.999");
    CHECK(effective.at("eps_end") == "0.01");
    CHECK(effective.at("target_update") == "episode");
    CHECK(effective.at("bootstrap_truncated") == "false");
    CHECK(effective.at("loss") == "mse");
    CHECK(effective.at("grad_clip") == "0");
  }
  CHECK(paper.early_fall_reward == -100.0);
  REQUIRE(paper.solve_rule.has_value());
  CHECK(paper.solve_rule->text() == "mean of the last 10 returns >= 490");

  // The options the preset added are each checked like every other setting.
  const std::vector<std::pair<std::string, agents::SettingValue>> bad = {
      {"eps_schedule", std::string("cosine")}, {"eps_decay", 0.0},    {"eps_decay", 1.5},
      {"target_update", std::string("sometimes")}, {"bootstrap_truncated", std::string("maybe")}};
  for (const auto& [key, value] : bad) {
    INFO(key << " = " << agents::to_text(value));
    CHECK_THROWS_AS(agents::describe_config("tc-dqn", {{key, value}}), agents::ConfigError);
  }
  CHECK_THROWS_WITH(agents::describe_config("ddpg", {{"critic_target", std::string("never")}}),
                    Contains("hard, polyak, episode"));
  CHECK_THROWS_AS(clients::preset("paperish", "cartpole", "tc-dqn"), std::invalid_argument);
}

TEST_CASE("the paper preset's stop rule counts a last-10 mean of exactly 490", "[presets]") {
  clients::RunReport paper("cartpole", "dqn", 1, clients::preset("paper", "cartpole", "tc-dqn").solve_rule);
  clients::RunReport usual("cartpole", "dqn", 1);
  for (int i = 0; i < 9; ++i) {
    paper.add_episode(500, 500, 500 * (i + 1));
    usual.add_episode(500, 500, 500 * (i + 1));
  }
  paper.add_episode(400, 400, 4900);
  usual.add_episode(400, 400, 4900);
  CHECK(paper.solved());
  CHECK_FALSE(usual.solved());
}

TEST_CASE("run options take the preset's settings beneath --set and its shaping", "[presets]") {
  clients::RunOptions options;
  options.preset = "paper";
  options.set = {"hidden=32,32"};
  clients::finish_run_options(options);
  CHECK(options.early_fall_reward == -100.0);
  const auto settings = clients::load_settings(options);
  CHECK(agents::to_text(settings.at("hidden")) == "\"32,32\"");
  CHECK(agents::to_text(settings.at("target_update")) == "\"episode\"");

  clients::RunOptions pendulum;
  pendulum.env = "pendulum";
  pendulum.preset = "paper";
  clients::finish_run_options(pendulum);
  CHECK_FALSE(pendulum.early_fall_reward.has_value());
  CHECK(agents::to_text(clients::load_settings(pendulum).at("noise")) == "\"ou\"");
}

TEST_CASE("the --show-config listing shows any algorithm's settings without --env", "[presets]") {
  clients::RunOptions options;  // env defaults to cartpole
  options.algo = "tc-ddpg";
  options.show_config = true;
  REQUIRE_NOTHROW(clients::finish_run_options(options));
  CHECK_THAT(clients::config_listing(options, clients::load_settings(options)), Contains("critic_hidden"));
}

TEST_CASE("the config listing with --env lists that env's settings, a plant's own mpc settings among them", "[presets]") {
  clients::RunOptions options;
  options.env = "heating";
  options.env_given = true;
  options.algo = "mpc";
  options.preset = "building-15min";
  options.show_config = true;
  REQUIRE_NOTHROW(clients::finish_run_options(options));
  const std::string listing = clients::config_listing(options, clients::load_settings(options));
  CHECK_THAT(listing, Contains("block = 1\n"));
  CHECK_THAT(listing, Contains("scheduled_comfort_bands = 0,8,20,23.5,16,26,20"));
}

TEST_CASE("tcrl-train's building preset is the server's, with the plant's raw signals", "[clients][presets]") {
  const clients::Preset building = clients::preset("building-15min", "cooling", "tc-hybrid");
  CHECK(building.settings == agents::session_preset("building-15min", "tc-hybrid"));
  CHECK(building.keep_best_every == 20);  // tcrl-train's, unless --keep-best is given
  CHECK(clients::preset("tcrl", "cooling", "tc-hybrid").keep_best_every == 0);
  CHECK(building.settings.count("obs_low") == 0);  // no declared ranges, unlike tcrl's own on cooling
  CHECK(clients::preset("tcrl", "cooling", "tc-hybrid").settings.count("obs_low") == 1);
}

TEST_CASE("the mpc preset on the heat pump declares its forecast, its price and its occupancy's comfort band",
          "[clients][presets]") {
  const clients::Preset heating = clients::preset("building-15min", "heating", "mpc");
  CHECK(std::get<std::vector<double>>(heating.settings.at("exogenous")) == std::vector<double>{2, 5, 6, 7, 8});
  CHECK(std::get<std::vector<double>>(heating.settings.at("tariffs")) == std::vector<double>{5});
  // 80 c per K·h over a 15-minute step: 20 c per K; 20-23.5 °C occupied, 16-26 °C otherwise.
  CHECK(std::get<std::vector<double>>(heating.settings.at("scheduled_comfort_bands")) ==
        std::vector<double>{0, 8, 20, 23.5, 16, 26, 20});
  CHECK(heating.settings.count("comfort_margin") == 1);
  CHECK(std::get<double>(heating.settings.at("block")) == 1.0);  // over the building preset's hour
  CHECK(std::get<double>(heating.settings.at("value_states")) == 128.0);  // the fitted-value plan
  CHECK_NOTHROW(agents::make_agent({"mpc", envs::HeatingPlant::kObsDim, agents::ActionSpace{4, {-1.0f}, {1.0f}},
                                    heating.settings, 1}));
}
