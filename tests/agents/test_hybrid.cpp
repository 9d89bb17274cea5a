#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <sstream>

#include "agents/agent_factory.h"
#include "acting_agent.h"

using namespace tcrl;

namespace {

const agents::ActionSpace kSpace{2, {-1.0f}, {1.0f}};  // a set-point from 2 and one valve

std::unique_ptr<agents::Agent> make(const std::string& algo, agents::Settings settings = {}, std::uint64_t seed = 3) {
  return agents::make_agent({algo, 1, kSpace, std::move(settings), seed});
}

// A one-step plant: set-point 1 earns 0.5, and the valve is best at -0.6 under set-point 0
// and at +0.6 under set-point 1.
double reward_of(const agents::Action& a) {
  const double target = a.discrete == 1 ? 0.6 : -0.6;
  const double d = a.continuous.at(0) - target;
  return (a.discrete == 1 ? 0.5 : 0.0) - d * d;
}

void train(agents::Agent& agent, int steps, std::uint64_t seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::uniform_real_distribution<float> u(-1, 1);
  testing::ActingAgent actor(agent);
  for (int t = 0; t < steps; ++t) {
    const std::vector<float> obs = {u(rng)};
    const agents::Action a = actor.act(obs, true);
    actor.learn({obs, a, static_cast<float>(reward_of(a)), obs, true, false});
  }
}

const agents::Settings kFast = {{"dqn_hidden", std::string("32")}, {"ddpg_actor_hidden", std::string("32")},
                                {"ddpg_critic_hidden", std::string("32")}, {"dqn_learning_starts", 200.0},
                                {"ddpg_learning_starts", 200.0}, {"dqn_eps_decay_steps", 1000.0},
                                {"dqn_batch", 32.0}, {"ddpg_batch", 32.0}};

}  // namespace

TEST_CASE("hybrid agents answer a discrete choice and a box action from one observation", "[agents][hybrid]") {
  for (const std::string algo : {"hybrid", "tc-hybrid"}) {
    INFO(algo);
    auto agent = make(algo, kFast);
    testing::ActingAgent actor(*agent);
    for (int i = 0; i < 50; ++i) {
      const agents::Action a = actor.act(std::vector<float>{0.3f}, true);
      CHECK((a.discrete >= 0 && a.discrete < 2));
      REQUIRE(a.continuous.size() == 1);
      CHECK(std::abs(a.continuous[0]) <= 1.0f);
    }
    train(*agent, 400, 1);
    // Both heads learned every transition after their warm-up: 201 steps each.
    CHECK(agent->stats().gradient_steps == 2 * 201);
    CHECK(agent->stats().env_steps == 400);
  }
}

TEST_CASE("a hybrid agent learns the set-point and the valve setting that goes with it", "[agents][hybrid][learning]") {
  for (const std::string algo : {"hybrid", "tc-hybrid"}) {
    INFO(algo);
    auto agent = make(algo, kFast);
    train(*agent, 4000, 2);
    testing::ActingAgent actor(*agent);
    int good = 0;
    for (int i = 0; i < 100; ++i) {
      const agents::Action a = actor.act(std::vector<float>{-1.0f + 0.02f * i}, false);
      good += a.discrete == 1 && std::abs(a.continuous[0] - 0.6f) < 0.2f;
    }
    CHECK(good >= 90);
  }
}

TEST_CASE("a hybrid agent's state survives a save and load", "[agents][hybrid]") {
  auto agent = make("tc-hybrid", kFast);
  train(*agent, 500, 4);
  std::stringstream bytes;
  nn::StateWriter out(bytes);
  agent->save_state(out);
  auto restored = make("tc-hybrid", kFast, 99);  // another seed: every weight comes from the state
  nn::StateReader in(bytes);
  restored->load_state(in);
  testing::ActingAgent original_actor(*agent), restored_actor(*restored);
  for (float x : {-0.8f, -0.1f, 0.4f, 0.9f}) {
    const agents::Action a = original_actor.act(std::vector<float>{x}, false);
    const agents::Action b = restored_actor.act(std::vector<float>{x}, false);
    CHECK(a.discrete == b.discrete);
    CHECK(a.continuous == b.continuous);
  }
  CHECK(restored->stats().gradient_steps == agent->stats().gradient_steps);
}

TEST_CASE("hybrid settings name their head, and a hybrid needs both action parts", "[agents][hybrid][config]") {
  auto field_of = [](const std::string& algo, const agents::ActionSpace& space, agents::Settings settings) {
    try {
      agents::make_agent({algo, 1, space, std::move(settings), 1});
    } catch (const agents::ConfigError& e) {
      return std::string(e.field()) + ": " + e.what();
    }
    return std::string("built");
  };
  CHECK_THAT(field_of("hybrid", kSpace, {{"dqn_lr", -1.0}}), Catch::Matchers::StartsWith("dqn_lr: dqn_lr = -1"));
  CHECK_THAT(field_of("tc-hybrid", kSpace, {{"ddpg_tc_weight", -2.0}}), Catch::Matchers::StartsWith("ddpg_tc_weight"));
  CHECK_THAT(field_of("hybrid", kSpace, {{"tc_weight", 1.0}}), Catch::Matchers::StartsWith("tc_weight"));  // unknown
  CHECK_THAT(field_of("hybrid", kSpace, {{"dqn_tc_weight", 1.0}}), Catch::Matchers::StartsWith("dqn_tc_weight"));
  CHECK_THAT(field_of("hybrid", agents::ActionSpace::discrete(2), {}),
             Catch::Matchers::StartsWith("action") && Catch::Matchers::Contains("dqn"));
  CHECK_THAT(field_of("tc-ddpg", kSpace, {}), Catch::Matchers::StartsWith("action") && Catch::Matchers::Contains("tc-hybrid"));
  CHECK(field_of("hybrid", kSpace, {{"condition_on_discrete", false}, {"obs_scaling", std::string("running")}}) == "built");
}
