#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <set>
#include <sstream>

#include "agents/agent_factory.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"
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
  for (const auto& [algo, relabel] : {std::pair{"hybrid", false}, std::pair{"tc-hybrid", false}, std::pair{"tc-hybrid", true}}) {
    INFO(algo << (relabel ? ", relabel_next_choice" : ""));
    agents::Settings settings = kFast;
    if (relabel) settings["relabel_next_choice"] = true;
    auto agent = make(algo, settings);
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

TEST_CASE("a DQN head's batched greedy choices are its one-row choices, past its batch size", "[agents][hybrid]") {
  agents::DqnConfig config;
  config.hidden = {16};
  config.batch = 8;  // nets sized for 16 rows: 40 rows go in three passes
  agents::DqnAgent dqn("dqn", config, 2, agents::ActionSpace::discrete(4), 5);
  nn::Matrix obs(40, 2);
  for (int i = 0; i < 40; ++i) obs.row(i) << std::sin(0.7f * i), std::cos(1.3f * i);
  std::vector<int> batched;
  dqn.greedy_actions(obs, batched);
  REQUIRE(batched.size() == 40);
  std::set<int> seen;
  for (int i = 0; i < 40; ++i) {
    const std::vector<float> row = {obs(i, 0), obs(i, 1)};
    CHECK(batched[i] == dqn.greedy_action(row));
    seen.insert(batched[i]);
  }
  CHECK(seen.size() > 1);  // the rows do not all agree, so the comparison says something
}

TEST_CASE("the DDPG head's next-input hook rewrites the sampled batch before its targets", "[agents][hybrid]") {
  agents::DdpgConfig config;
  config.actor_hidden = config.critic_hidden = {8};
  config.batch = 4;
  config.learning_starts = 0;
  agents::DdpgAgent ddpg("ddpg", config, 2, agents::ActionSpace::box({-1.0f}, {1.0f}), 6);
  int calls = 0;
  ddpg.set_next_input_hook([&](Eigen::Map<nn::Matrix> next) {
    ++calls;
    CHECK(next.rows() == 4);
    CHECK(next.cols() == 2);
    next.col(1).setConstant(42.0f);
  });
  const agents::Action a{-1, {0.5f}};
  for (int t = 0; t < 6; ++t) {
    const std::vector<float> obs = {0.1f * t, -1.0f}, next = {0.1f * t + 0.1f, -1.0f};
    ddpg.observe({obs, a, 1.0f, next, false, false});
  }
  ddpg.train_step();
  CHECK(calls == 1);
  for (int i = 0; i < 4; ++i) {
    CHECK(ddpg.last_batch().next_obs()(i, 1) == 42.0f);
    CHECK(ddpg.last_batch().obs()(i, 1) == -1.0f);  // s is left alone
  }
}

TEST_CASE("relabelling the next choice changes what bootstrapped targets learn, and only those", "[agents][hybrid]") {
  // The same seed and transitions with relabel_next_choice off and on: after terminal
  // transitions (no bootstrap) both agents are the same byte for byte; after bootstrapped
  // ones they differ, so the relabelled choice reaches the DDPG head's targets. (Plain
  // hybrid: TC-DDPG's TC term reads s' even after a terminal transition.)
  auto state_after = [](bool relabel, bool terminal) {
    agents::Settings settings = kFast;
    settings["relabel_next_choice"] = relabel;
    auto agent = make("hybrid", settings);
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(-1, 1);
    testing::ActingAgent actor(*agent);
    for (int t = 0; t < 600; ++t) {
      const std::vector<float> obs = {u(rng)}, next = {u(rng)};
      const agents::Action a = actor.act(obs, true);
      actor.learn({obs, a, static_cast<float>(reward_of(a)), next, terminal, false});
    }
    std::stringstream bytes;
    nn::StateWriter out(bytes);
    agent->save_state(out);
    return bytes.str();
  };
  CHECK(state_after(false, true) == state_after(true, true));
  CHECK(state_after(false, false) != state_after(true, false));
}
