#include <catch2/catch.hpp>

#include <sstream>
#include <tuple>

#include "agents/agent_factory.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"
#include "acting_agent.h"

using namespace tcrl;

namespace {

using testing::feed;
using testing::weights;

std::unique_ptr<agents::Agent> make(const std::string& algo, agents::Settings settings) {
  const bool discrete = agents::find_algorithm(algo).first_kind() == agents::ActionKind::discrete;
  return agents::make_agent({algo, 3,
                             discrete ? agents::ActionSpace::discrete(3)
                                      : agents::ActionSpace::box({-2.0f}, {2.0f}),
                             std::move(settings), 5});
}

}  // namespace

TEST_CASE("the TC gate skips a target copy when L_TC exceeds eta and counts it", "[agents][gate]") {
  for (const std::string algo : {"tc-dqn", "tc-ddpg"}) {
    auto gated = make(algo, {{"tc_eta", 0.0}, {"target_every", 10.0}, {"learning_starts", 20.0},
                             {"batch", 16.0}});
    feed(*gated, 120, 1);
    const auto s = gated->stats();
    INFO(algo);
    CHECK(s.gradient_steps == 101);
    CHECK(s.last_tc_loss > 0.0f);
    CHECK(s.target_updates == 0);
    CHECK(s.skipped_target_updates == 10);
  }
}

TEST_CASE("the TC gate takes the target copy when L_TC is within eta", "[agents][gate]") {
  for (const std::string algo : {"tc-dqn", "tc-ddpg"}) {
    auto open = make(algo, {{"tc_eta", 1e9}, {"target_every", 10.0}, {"learning_starts", 20.0},
                            {"batch", 16.0}});
    feed(*open, 120, 1);
    INFO(algo);
    CHECK(open->stats().target_updates == 10);
    CHECK(open->stats().skipped_target_updates == 0);
    auto ungated = make(algo, {{"target_every", 10.0}, {"learning_starts", 20.0}, {"batch", 16.0}});
    feed(*ungated, 120, 1);
    CHECK(ungated->stats().target_updates == 10);
  }
}

TEST_CASE("a skipped copy leaves the target net unchanged", "[agents][gate]") {
  agents::TcDqnConfig c;
  c.target_every = 5;
  c.learning_starts = 10;
  c.batch = 8;
  c.tc.eta = 0.0f;
  agents::DqnAgent gated("tc-dqn", c, 3, agents::ActionSpace::discrete(3), 5);
  c.tc.eta.reset();
  agents::DqnAgent open("tc-dqn", c, 3, agents::ActionSpace::discrete(3), 5);
  const auto initial = weights(gated.target_net());
  REQUIRE(initial == weights(open.target_net()));  // same seed: same starting nets
  feed(gated, 60, 2);
  feed(open, 60, 2);
  // eta 0 refuses every copy (L_TC > 0): the target keeps its first weights while the online
  // net learns; without a gate the target follows the online net.
  CHECK(gated.stats().skipped_target_updates > 0);
  CHECK(gated.stats().target_updates == 0);
  CHECK(weights(gated.target_net()) == initial);
  CHECK(weights(gated.online_net()) != initial);
  CHECK(open.stats().target_updates > 0);
  CHECK(weights(open.target_net()) != initial);
}

TEST_CASE("plain DQN and DDPG report no TC loss and never skip", "[agents]") {
  for (const std::string algo : {"dqn", "ddpg"}) {
    auto agent = make(algo, {{"learning_starts", 20.0}, {"batch", 16.0}});
    feed(*agent, 300, 3);
    INFO(algo);
    CHECK(agent->stats().last_tc_loss == 0.0f);
    CHECK(agent->stats().skipped_target_updates == 0);
    CHECK(agent->stats().last_td_loss > 0.0f);
  }
}

TEST_CASE("gradient steps follow updates_per_step from learning_starts on", "[agents]") {
  auto agent = make("tc-dqn", {{"learning_starts", 50.0}, {"batch", 16.0}, {"updates_per_step", 0.5}});
  feed(*agent, 49, 4);
  CHECK(agent->stats().gradient_steps == 0);
  feed(*agent, 51, 4);  // 100 env steps in all: steps 50..100 owe 51 * 0.5
  CHECK(agent->stats().env_steps == 100);
  CHECK(agent->stats().gradient_steps == 25);
  CHECK(agent->gradient_steps_due() == 0);
}

TEST_CASE("epsilon decays linearly from eps_start to eps_end", "[agents]") {
  agents::DqnConfig c;
  c.eps_decay_steps = 100;
  c.learning_starts = 1000;
  agents::DqnAgent agent("dqn", c, 3, agents::ActionSpace::discrete(2), 1);
  CHECK(agent.epsilon() == Approx(1.0));
  feed(agent, 50, 1);
  CHECK(agent.epsilon() == Approx(1.0 - 0.5 * 0.95));
  feed(agent, 100, 1);
  CHECK(agent.epsilon() == Approx(0.05));
  CHECK(agent.stats().epsilon == Approx(0.05));
}

TEST_CASE("agents refuse observations and actions of the wrong size", "[agents]") {
  for (const std::string algo : {"dqn", "ddpg"}) {
    auto agent = make(algo, {});
    testing::ActingAgent actor(*agent);
    const std::vector<float> wrong = {1, 2}, right = {1, 2, 3};
    CHECK_THROWS_AS(actor.act(wrong, true), std::invalid_argument);
    CHECK_THROWS_AS(actor.act(wrong, false), std::invalid_argument);
    const agents::Action bad = algo == "dqn" ? agents::Action{7, {}} : agents::Action{-1, {0.1f, 0.2f}};
    CHECK_THROWS_AS(agent->observe({right, bad, 0, right, false, false}), std::invalid_argument);
    CHECK(agent->stats().env_steps == 0);
  }
}

TEST_CASE("DDPG actions stay in the box and greedy actions are repeatable", "[agents]") {
  for (const std::string noise : {"gaussian", "ou"}) {
    auto agent = agents::make_agent({"tc-ddpg", 3, agents::ActionSpace::box({-1.0f, 10.0f}, {3.0f, 11.0f}),
                                     {{"learning_starts", 10.0}, {"noise", noise}, {"noise_sigma", 5.0},
                                      {"batch", 8.0}},
                                     2});
    feed(*agent, 40, 1);
    testing::ActingAgent actor(*agent);
    actor.begin_episode();
    const std::vector<float> obs = {0.1f, 0.2f, 0.3f};
    for (int i = 0; i < 200; ++i) {
      const auto a = actor.act(obs, true);
      REQUIRE(a.continuous.size() == 2);
      CHECK(a.continuous[0] >= -1.0f);
      CHECK(a.continuous[0] <= 3.0f);
      CHECK(a.continuous[1] >= 10.0f);
      CHECK(a.continuous[1] <= 11.0f);
    }
    CHECK(actor.act(obs, false).continuous == actor.act(obs, false).continuous);
    CHECK(agent->stats().noise_scale == Approx(5.0 * 2.0));
    const std::vector<float> scales = agent->stats().noise_scales;  // per dimension: half-ranges 2 and 0.5
    REQUIRE(scales.size() == 2);
    CHECK(scales[0] == Approx(5.0 * 2.0));
    CHECK(scales[1] == Approx(5.0 * 0.5));
  }
}

TEST_CASE("DDPG acts uniformly at random before learning_starts", "[agents]") {
  auto agent = agents::make_agent({"ddpg", 3, agents::ActionSpace::box({-2.0f}, {2.0f}),
                                   {{"learning_starts", 1000.0}}, 3});
  testing::ActingAgent actor(*agent);
  const std::vector<float> obs = {0, 0, 0};
  double sum = 0, sum_sq = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const float a = actor.act(obs, true).continuous[0];
    sum += a;
    sum_sq += a * a;
  }
  CHECK(sum / n == Approx(0.0).margin(0.1));
  CHECK(sum_sq / n == Approx(16.0 / 12).margin(0.1));  // variance of U(-2, 2)
}

TEST_CASE("a delayed actor learns on every policy_delay-th gradient step only", "[agents]") {
  for (const int delay : {1, 3}) {
    INFO("policy_delay " << delay);
    auto agent = make("tc-ddpg", {{"learning_starts", 20.0}, {"batch", 8.0}, {"policy_delay", double(delay)}});
    testing::ActingAgent actor(*agent);
    nn::Rng rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    const std::vector<float> probe = {0.3f, -0.2f, 0.5f};
    int changes = 0, changes_off_schedule = 0;
    float before = actor.act(probe, false).continuous[0];
    for (int t = 0; t < 200; ++t) {
      const std::vector<float> obs = {u(rng), u(rng), u(rng)}, next = {u(rng), u(rng), u(rng)};
      actor.learn({obs, actor.act(obs, true), u(rng), next, false, false});
      const float after = actor.act(probe, false).continuous[0];
      if (after != before) {
        ++changes;
        if (agent->stats().gradient_steps % delay != 0) ++changes_off_schedule;
      }
      before = after;
    }
    const std::int64_t steps = agent->stats().gradient_steps;
    CHECK(steps == 181);
    CHECK(changes == steps / delay);
    CHECK(changes_off_schedule == 0);
  }
}

TEST_CASE("an agent restored from its state goes on exactly as the original", "[agents][checkpoint]") {
  for (const auto& [algo, twin] : {std::pair<std::string, bool>{"tc-dqn", false}, {"ddpg", false}, {"tc-ddpg", true}}) {
    INFO(algo << (twin ? " with twin critics" : ""));
    agents::Settings settings = {{"learning_starts", 50.0}, {"batch", 16.0}, {"target_every", 7.0}};
    if (twin) settings["twin_critic"] = true;
    auto original = make(algo, settings);
    feed(*original, 300, 1);
    std::stringstream state;
    nn::StateWriter writer(state);
    original->save_state(writer);
    auto restored = make(algo, settings);
    nn::StateReader reader(state);
    restored->load_state(reader);
    feed(*original, 200, 2);
    feed(*restored, 200, 2);
    const auto a = original->stats(), b = restored->stats();
    CHECK(a.env_steps == 500);
    CHECK(b.env_steps == a.env_steps);
    CHECK(b.gradient_steps == a.gradient_steps);
    CHECK(b.target_updates == a.target_updates);
    CHECK(b.last_td_loss == a.last_td_loss);
    CHECK(b.last_tc_loss == a.last_tc_loss);
  }
}

TEST_CASE("a state that does not fit the agent is refused", "[agents][checkpoint]") {
  auto small = make("dqn", {{"hidden", std::string("8")}});
  std::stringstream state;
  nn::StateWriter writer(state);
  small->save_state(writer);
  auto other = make("dqn", {});
  nn::StateReader reader(state);
  CHECK_THROWS_AS(other->load_state(reader), std::runtime_error);
  std::stringstream truncated(state.str().substr(0, 100));
  nn::StateReader short_reader(truncated);
  CHECK_THROWS_AS(make("dqn", {{"hidden", std::string("8")}})->load_state(short_reader), std::runtime_error);
}

TEST_CASE("an overflowing loss skips the update instead of poisoning the weights", "[agents]") {
  for (const auto& [algo, twin] : {std::pair<std::string, bool>{"tc-dqn", false}, {"tc-ddpg", false}, {"tc-ddpg", true}}) {
    INFO(algo << (twin ? " with twin critics" : ""));
    agents::Settings settings = {{"learning_starts", 20.0}, {"batch", 8.0}};
    if (twin) settings["twin_critic"] = true;
    auto agent = make(algo, settings);
    const std::vector<float> obs = {0.1f, 0.2f, 0.3f};
    testing::ActingAgent actor(*agent);
    const agents::Action greedy_before = actor.act(obs, false);
    for (int t = 0; t < 40; ++t) {
      const agents::Action a = actor.act(obs, true);
      actor.learn({obs, a, 3.0e38f, obs, false, false});  // finite, but its square is not
    }
    CHECK(agent->stats().nonfinite_steps > 0);
    agent->publish(actor.policy());
    const agents::Action greedy_after = actor.act(obs, false);
    CHECK(greedy_after.discrete == greedy_before.discrete);
    CHECK(greedy_after.continuous == greedy_before.continuous);
    for (float v : greedy_after.continuous) CHECK(std::isfinite(v));
    CHECK(agent->nets_finite());
  }
}

TEST_CASE("with lr 1, gamma 1 and no clipping, inputs at the 1e6 bound never make a net non-finite", "[agents]") {
  // Losses that stay finite while gradients pass 1e19: their squares overflowed Adam's
  // second moment and the weights turned NaN for good before Adam refused such steps.
  for (const std::string algo : {"dqn", "ddpg"}) {
    INFO(algo);
    const agents::Settings settings =
        algo == "dqn" ? agents::Settings{{"lr", 1.0}, {"gamma", 1.0}, {"grad_clip", 0.0}, {"learning_starts", 32.0},
                                         {"batch", 32.0}}
                      : agents::Settings{{"actor_lr", 1.0}, {"critic_lr", 1.0}, {"gamma", 1.0}, {"grad_clip", 0.0},
                                         {"learning_starts", 32.0}, {"batch", 32.0}};
    const int obs_dim = 1000;
    auto agent = agents::make_agent({algo, obs_dim,
                                     algo == "dqn" ? agents::ActionSpace::discrete(2)
                                                   : agents::ActionSpace::box({-1.0f}, {1.0f}),
                                     settings, 5});
    nn::Rng rng(9);
    std::bernoulli_distribution coin(0.5);
    const auto bound = [&] { return coin(rng) ? 1e6f : -1e6f; };
    testing::ActingAgent actor(*agent);
    actor.begin_episode();
    std::vector<float> obs(obs_dim), next(obs_dim);
    for (int t = 0; t < 100; ++t) {
      for (auto& v : obs) v = bound();
      for (auto& v : next) v = bound();
      const agents::Action a = actor.act(obs, true);
      actor.learn({obs, a, bound(), next, false, false});
    }
    CHECK(agent->stats().gradient_steps > 60);
    CHECK(agent->stats().nonfinite_steps > 0);  // the overflowing steps were refused, and counted
    CHECK(agent->nets_finite());
    agent->publish(actor.policy());
    const agents::Action greedy = actor.act(obs, false);
    for (float v : greedy.continuous) CHECK(std::isfinite(v));
  }
}

TEST_CASE("a policy answers from its last published snapshot while the agent trains", "[agents][policy]") {
  for (const std::string algo : {"tc-ddpg", "dqn"}) {
    INFO(algo);
    auto agent = make(algo, {{"learning_starts", 50.0}, {"batch", 16.0}});
    feed(*agent, 100, 1);
    auto policy = agent->make_policy(11);
    agent->publish(*policy);
    nn::Matrix obs(1, 3);
    obs << 0.3f, -0.7f, 0.1f;
    auto output = [&] {
      const nn::ConstMatrixMap y = dynamic_cast<agents::NetPolicy&>(*policy).net().forward(obs);
      return std::vector<float>(y.data(), y.data() + y.size());
    };
    const auto published = output();

    feed(*agent, 200, 2);  // the agent's own nets move on
    CHECK(agent->stats().gradient_steps > 100);
    CHECK(output() == published);  // the snapshot is untouched until the next publish

    agent->publish(*policy);
    CHECK(output() != published);
    // Published, it acts as a policy made from the agent's current nets.
    auto fresh = agent->make_policy(12);
    agents::ActorSlot stream;
    const std::vector<double> row(obs.data(), obs.data() + 3);
    const agents::Action from_policy = policy->act({.obs = row, .explore = false, .env_steps = agent->stats().env_steps}, stream);
    const agents::Action from_fresh = fresh->act({.obs = row, .explore = false, .env_steps = agent->stats().env_steps}, stream);
    CHECK(from_policy.discrete == from_fresh.discrete);
    CHECK(from_policy.continuous == from_fresh.continuous);
  }
}

TEST_CASE("each algorithm's policy says how an export computes its action", "[agents][export]") {
  const agents::ActionSpace discrete = agents::ActionSpace::discrete(3), box = agents::ActionSpace::box({-2.0f}, {2.0f});
  const agents::ActionSpace hybrid{3, {-1.0f}, {1.0f}};
  const std::vector<std::tuple<std::string, agents::ActionSpace, agents::ExportKind>> cases = {
      {"dqn", discrete, agents::ExportKind::argmax},   {"tc-dqn", discrete, agents::ExportKind::argmax},
      {"ddpg", box, agents::ExportKind::box},          {"tc-ddpg", box, agents::ExportKind::box},
      {"hybrid", hybrid, agents::ExportKind::hybrid}, {"tc-hybrid", hybrid, agents::ExportKind::hybrid}};
  for (const auto& [algo, space, kind] : cases) {
    INFO(algo);
    auto agent = agents::make_agent({algo, 3, space, {}, 5});
    const auto policy = agent->make_policy(1);
    CHECK(policy->export_kind() == kind);
    CHECK(policy->clone()->export_kind() == kind);
  }
}
