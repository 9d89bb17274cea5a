#include <catch2/catch.hpp>

#include "agents/agent_factory.h"
#include "agents/config_fields.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"

using namespace tcrl;
using Catch::Matchers::Contains;

namespace {

// The ConfigError a setting raises for algo, as (field, message).
std::pair<std::string, std::string> error_of(const std::string& algo, const agents::Settings& settings) {
  try {
    agents::describe_config(algo, settings);
  } catch (const agents::ConfigError& e) {
    return {e.field(), e.what()};
  }
  FAIL("no ConfigError for " << algo);
  return {};
}

}  // namespace

TEST_CASE("defaults are those of docs/ALGORITHMS.md's table", "[config]") {
  agents::TcDqnConfig dqn;
  CHECK(dqn.hidden == std::vector<int>{64, 64});
  CHECK(dqn.batch == 64);
  CHECK(dqn.gamma == 0.995f);
  CHECK(dqn.lr == 1.5e-3f);
  CHECK(dqn.eps_schedule == agents::EpsilonSchedule::linear);
  CHECK(dqn.bootstrap_truncated);
  CHECK(dqn.replay_capacity == 50000);
  CHECK(dqn.target_every == 30);
  CHECK(agents::DqnConfig().target_every == 100);
  CHECK(dqn.loss == nn::LossKind::mse);
  CHECK(dqn.tc.weight == 1.0f);
  CHECK_FALSE(dqn.tc.eta.has_value());
  agents::DdpgConfig ddpg;
  CHECK(ddpg.batch == 100);
  CHECK(ddpg.critic_target == agents::TargetUpdate::polyak);
  CHECK(ddpg.target_noise == 0.0f);
  agents::TcDdpgConfig tc_ddpg;
  CHECK(tc_ddpg.critic_target == agents::TargetUpdate::hard);
  CHECK(tc_ddpg.target_every == 50);
  CHECK(ddpg.target_every == 200);
  CHECK(tc_ddpg.target_noise == 0.2f);
  CHECK(tc_ddpg.target_noise_clip == 0.5f);
  REQUIRE_NOTHROW(agents::validate(dqn));
  REQUIRE_NOTHROW(agents::validate(tc_ddpg));
}

TEST_CASE("an out-of-range setting names the field, the value and the range", "[config]") {
  auto [field, message] = error_of("tc-dqn", {{"lr", std::string("-1")}});
  CHECK(field == "lr");
  CHECK_THAT(message, Contains("lr = \"-1\"") && Contains("(0, 1]"));

  std::tie(field, message) = error_of("ddpg", {{"batch", 0.0}});
  CHECK(field == "batch");
  CHECK_THAT(message, Contains("batch = 0") && Contains("[1, 4096]"));

  std::tie(field, message) = error_of("tc-ddpg", {{"tc_eta", -0.5}});
  CHECK(field == "tc_eta");
  CHECK_THAT(message, Contains("-0.5") && Contains("none"));

  std::tie(field, message) = error_of("dqn", {{"gamma", std::string("1.5")}});
  CHECK(field == "gamma");
  CHECK_THAT(message, Contains("[0, 1]"));
}

TEST_CASE("noise_sigma_end is bounded like noise_sigma", "[config]") {
  for (const std::string algo : {"ddpg", "tc-ddpg"}) {
    auto [field, message] = error_of(algo, {{"noise_sigma_end", 3.4e38}});
    CHECK(field == "noise_sigma_end");
    CHECK_THAT(message, Contains("[0, 1000]"));
    CHECK_NOTHROW(agents::describe_config(algo, {{"noise_sigma_end", 1e3}}));
    CHECK_NOTHROW(agents::describe_config(algo, {{"noise_sigma_end", std::string("none")}}));
  }
  auto [field, message] = error_of("tc-hybrid", {{"ddpg_noise_sigma_end", 1e4}});
  CHECK(field == "ddpg_noise_sigma_end");
}

TEST_CASE("wrong types, NaN, fractions and unknown names are refused", "[config]") {
  CHECK(error_of("dqn", {{"lr", std::string("fast")}}).first == "lr");
  CHECK(error_of("dqn", {{"lr", std::nan("")}}).first == "lr");
  CHECK(error_of("dqn", {{"batch", 32.5}}).first == "batch");
  CHECK(error_of("dqn", {{"double_dqn", std::string("yes")}}).first == "double_dqn");
  CHECK(error_of("dqn", {{"loss", std::string("l1")}}).first == "loss");
  CHECK(error_of("dqn", {{"hidden", std::string("64,0")}}).first == "hidden");
  CHECK(error_of("dqn", {{"hidden", std::vector<double>{}}}).first == "hidden");
  auto [field, message] = error_of("dqn", {{"tc_weight", 1.0}});  // a TC field on plain DQN
  CHECK(field == "tc_weight");
  CHECK_THAT(message, Contains("unknown config field") && Contains("known: hidden"));
}

TEST_CASE("fields that must agree are checked together", "[config]") {
  CHECK(error_of("dqn", {{"batch", 128.0}, {"replay_capacity", 100.0}}).first == "batch");
  CHECK(error_of("tc-dqn", {{"eps_start", 0.1}, {"eps_end", 0.2}}).first == "eps_end");
}

TEST_CASE("OU noise that would grow without bound (theta * dt >= 2) is refused", "[config]") {
  const auto [field, message] = error_of("tc-ddpg", {{"noise", std::string("ou")}, {"ou_theta", 10.0}, {"ou_dt", 1.0}});
  CHECK(field == "ou_theta");
  CHECK_THAT(message, Contains("below 2"));
  CHECK(error_of("ddpg", {{"noise", std::string("ou")}, {"ou_theta", 1.0}, {"ou_dt", 2.0}}).first == "ou_theta");
  CHECK_NOTHROW(agents::describe_config("ddpg", {{"noise", std::string("ou")}, {"ou_theta", 1.9}, {"ou_dt", 1.0}}));
  // Gaussian noise does not use them.
  CHECK_NOTHROW(agents::describe_config("ddpg", {{"ou_theta", 10.0}, {"ou_dt", 1.0}}));
}

TEST_CASE("valid settings from text and typed values are applied", "[config]") {
  agents::TcDqnConfig c;
  agents::apply_settings(c, {{"hidden", std::string("32,16,8")}, {"lr", 0.002}, {"double_dqn", true},
                             {"tc_eta", std::string("0.25")}, {"target_update", std::string("polyak")}},
                         "tc-dqn");
  CHECK(c.hidden == std::vector<int>{32, 16, 8});
  CHECK(c.lr == 0.002f);
  CHECK(c.double_dqn);
  CHECK(c.tc.eta == 0.25f);
  CHECK(c.target_update == agents::TargetUpdate::polyak);
  agents::apply_settings(c, {{"tc_eta", std::string("none")}}, "tc-dqn");
  CHECK_FALSE(c.tc.eta.has_value());
}

TEST_CASE("a config set in code is validated when the agent is built", "[config]") {
  agents::DqnConfig dqn;
  dqn.gamma = 2.0f;
  agents::TcDdpgConfig ddpg;
  ddpg.batch = 0;
  auto field_of = [](const auto& build) {
    try {
      build();
    } catch (const agents::ConfigError& e) {
      return e.field();
    }
    return std::string("none: the agent was built");
  };
  CHECK(field_of([&] { agents::DqnAgent("dqn", dqn, 4, agents::ActionSpace::discrete(2), 1); }) == "gamma");
  CHECK(field_of([&] { agents::DdpgAgent("tc-ddpg", ddpg, 3, agents::ActionSpace::box({-1.0f}, {1.0f}), 1); }) == "batch");
}

TEST_CASE("the memory estimate counts the replay buffer and the nets", "[config]") {
  const agents::AgentSpec cartpole{"tc-dqn", 4, agents::ActionSpace::discrete(2), {}, 1};
  const double mb = agents::estimated_memory_bytes(cartpole) / double(1 << 20);
  CHECK(mb > 2.0);   // 50 000 transitions of 2 x 4 floats and flags alone take 2 MB
  CHECK(mb < 10.0);
  agents::AgentSpec huge = cartpole;
  huge.settings = {{"replay_capacity", 10000000.0}};
  huge.obs_dim = 1000;
  CHECK(agents::estimated_memory_bytes(huge) > 70e9);
  CHECK_THROWS_AS(agents::estimated_memory_bytes({"tc-dqn", 4, agents::ActionSpace::discrete(2), {{"lr", -1.0}}, 1}),
                  agents::ConfigError);
}

TEST_CASE("make_agent refuses unknown algorithms and mismatched spaces", "[config]") {
  auto field_of = [](const agents::AgentSpec& spec) {
    try {
      agents::make_agent(spec);
    } catch (const agents::ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  CHECK(field_of({"ppo", 4, agents::ActionSpace::discrete(2), {}, 1}) == "algo");
  CHECK(field_of({"dqn", 4, agents::ActionSpace::box({-1}, {1}), {}, 1}) == "action");
  CHECK(field_of({"tc-ddpg", 3, agents::ActionSpace::discrete(2), {}, 1}) == "action");
  CHECK(field_of({"ddpg", 3, agents::ActionSpace::box({1}, {-1}), {}, 1}) == "action");
  CHECK(field_of({"ddpg", 3, agents::ActionSpace::box({-1}, {std::nanf("")}), {}, 1}) == "action");
  CHECK(field_of({"dqn", 0, agents::ActionSpace::discrete(2), {}, 1}) == "obs_dim");
  CHECK(field_of({"dqn", 4, agents::ActionSpace::discrete(1), {}, 1}) == "action");
  CHECK(field_of({"dqn", 4, agents::ActionSpace::discrete(2), {{"lr", 0.0}}, 1}) == "lr");
}

TEST_CASE("a misspelt setting is answered with the names near it", "[config]") {
  auto [field, message] = error_of("dqn", {{"lrr", 0.1}});
  CHECK(field == "lrr");
  CHECK_THAT(message, Contains("(did you mean lr?)"));
  std::tie(field, message) = error_of("tc-hybrid", {{"dqn_gama", 0.9}});
  CHECK_THAT(message, Contains("did you mean dqn_gamma"));
  std::tie(field, message) = error_of("ddpg", {{"xyz", 1.0}});
  CHECK_THAT(message, !Contains("did you mean") && Contains("known: actor_hidden"));

  const std::vector<std::string> known = {"eps_start", "eps_end", "eps_decay_steps", "gamma", "target_every"};
  CHECK(agents::near_names("eps_decay", known) == std::vector<std::string>{"eps_decay_steps"});  // a part of it
  CHECK(agents::near_names("gmama", known) == std::vector<std::string>{"gamma"});                // a swap, a slip
  CHECK(agents::near_names("eps_strat", known).front() == "eps_start");
  CHECK(agents::near_names("replay", known).empty());
  CHECK(agents::did_you_mean("eps_en", known) == " (did you mean eps_end?)");
}
