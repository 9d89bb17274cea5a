// Exploration as a policy draws it: epsilon schedules and OU noise for batches.
#include <catch2/catch.hpp>

#include <cmath>

#include "agents/agent_factory.h"
#include "agents/dqn_agent.h"

using namespace tcrl;

namespace {

// Exploration noise of each row: explored action minus greedy action.
std::vector<float> noise_of(agents::Policy& policy, const nn::Matrix& obs, std::span<agents::ActorSlot> streams) {
  const auto explored = policy.act_preprocessed(obs, true, 1000, streams);
  const auto greedy = policy.act_preprocessed(obs, false, 1000);
  std::vector<float> noise;
  for (std::size_t i = 0; i < explored.size(); ++i) noise.push_back(explored[i].continuous[0] - greedy[i].continuous[0]);
  return noise;
}

double rms(const std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += double(x) * x;
  return std::sqrt(s / v.size());
}

std::vector<float> minus(const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<float> d;
  for (std::size_t i = 0; i < a.size(); ++i) d.push_back(a[i] - b[i]);
  return d;
}

}  // namespace

TEST_CASE("an act batch with OU noise gives each row its own OU process", "[agents][policy]") {
  // sigma 0.1 of the half-range 10: the OU step adds sigma sqrt(dt) = 0.1 per call, Gaussian noise 1.
  auto agent = agents::make_agent({"ddpg", 3, agents::ActionSpace::box({-10.0f}, {10.0f}),
                                   {{"learning_starts", 0.0}, {"noise", std::string("ou")}, {"ou_theta", 0.0}},
                                   4});
  auto policy = agent->make_policy(8);
  const int rows = 400;
  nn::Matrix obs = nn::Matrix::Zero(rows, 3);  // one observation repeated: only the noise differs
  std::vector<agents::ActorSlot> streams(rows);

  const auto first = noise_of(*policy, obs, streams);
  std::vector<float> previous = first, latest;
  for (int call = 0; call < 24; ++call) {
    latest = noise_of(*policy, obs, streams);
    CHECK(rms(minus(latest, previous)) == Approx(0.1).epsilon(0.15));  // one OU step per call
    previous = latest;
  }
  // After 25 steps of a driftless process, each row has wandered sigma sqrt(25 dt) = 0.5 from rest.
  CHECK(rms(latest) == Approx(0.5).epsilon(0.15));
  CHECK(rms(first) == Approx(0.1).epsilon(0.15));  // the rows start at rest

  // Without per-row streams the rows are independent draws of the Gaussian sigma, 1.
  const auto independent = noise_of(*policy, obs, {});
  CHECK(rms(independent) == Approx(1.0).epsilon(0.15));
  CHECK_THROWS_AS(policy->act_preprocessed(obs, true, 1000, std::span(streams).first(3)), std::invalid_argument);
}

TEST_CASE("a policy makes its streams' state: an actor's OU process, put back to rest by begin_episode",
          "[agents][policy]") {
  // sigma 0.1 of the half-range 10, no drift back: each explored act moves the process by about 0.1.
  const agents::Settings ou = {{"learning_starts", 0.0}, {"noise", std::string("ou")}, {"ou_theta", 0.0}};
  for (const char* algo : {"ddpg", "hybrid"}) {
    INFO(algo);
    const bool hybrid = std::string(algo) == "hybrid";
    agents::Settings settings;
    for (const auto& [key, value] : ou) settings[hybrid ? "ddpg_" + key : key] = value;
    if (hybrid) settings["dqn_eps_start"] = settings["dqn_eps_end"] = 0.0;  // the same choice every act
    const agents::ActionSpace space = hybrid ? agents::ActionSpace{2, {-10.0f}, {10.0f}}
                                             : agents::ActionSpace::box({-10.0f}, {10.0f});
    auto policy = agents::make_agent({algo, 3, space, settings, 4})->make_policy(8);
    const std::vector<double> obs = {0.0, 0.0, 0.0};
    agents::ActorSlot slot;
    const float greedy = policy->act({.obs = obs, .explore = false, .env_steps = 1000}, slot).continuous[0];
    REQUIRE(slot != nullptr);  // the first act made the stream's state
    auto noise_after = [&](int acts) {
      float noise = 0.0f;
      for (int i = 0; i < acts; ++i) noise = policy->act({.obs = obs, .explore = true, .env_steps = 1000}, slot).continuous[0] - greedy;
      return noise;
    };
    double wandered = 0.0, restarted = 0.0;
    for (int episode = 0; episode < 200; ++episode) {
      policy->begin_episode(slot);
      restarted += std::pow(noise_after(1), 2);
      wandered += std::pow(noise_after(24), 2);  // 25 steps from rest
    }
    CHECK(std::sqrt(restarted / 200) == Approx(0.1).epsilon(0.2));
    CHECK(std::sqrt(wandered / 200) == Approx(0.5).epsilon(0.2));
  }
}

TEST_CASE("a stream's state made by one kind of policy is refused by another", "[agents][policy]") {
  auto dqn = agents::make_agent({"dqn", 3, agents::ActionSpace::discrete(2), {}, 4})->make_policy(1);
  auto ddpg = agents::make_agent({"ddpg", 3, agents::ActionSpace::box({-1.0f}, {1.0f}), {{"learning_starts", 0.0}}, 4})
                  ->make_policy(1);
  const std::vector<double> obs = {0.0, 0.0, 0.0};
  agents::ActorSlot slot;
  dqn->begin_episode(slot);
  CHECK_THROWS_AS(ddpg->act({.obs = obs, .explore = true, .env_steps = 10}, slot), std::logic_error);
  CHECK_THROWS_AS(ddpg->begin_episode(slot), std::logic_error);
}

TEST_CASE("an actor that is no longer finite still answers finite actions in the box", "[agents][policy]") {
  auto agent = agents::make_agent({"ddpg", 3, agents::ActionSpace::box({-1.0f, 2.0f}, {3.0f, 4.0f}),
                                   {{"learning_starts", 0.0}}, 4});
  auto policy = agent->make_policy(8);
  for (nn::Parameter* p : dynamic_cast<agents::NetPolicy&>(*policy).net().parameters()) p->value.setConstant(std::nanf(""));
  agents::ActorSlot stream;
  for (const bool explore : {false, true}) {
    const agents::Action a = policy->act({.obs = std::vector<double>{0.1, 0.2, 0.3}, .explore = explore, .env_steps = 1000}, stream);
    REQUIRE(a.continuous.size() == 2);
    CHECK(a.continuous[0] == (explore ? a.continuous[0] : 1.0f));  // greedy: the box's centre
    CHECK(a.continuous[1] == (explore ? a.continuous[1] : 3.0f));
    for (int j = 0; j < 2; ++j) {
      CHECK(std::isfinite(a.continuous[j]));
      CHECK(a.continuous[j] >= (j == 0 ? -1.0f : 2.0f));
      CHECK(a.continuous[j] <= (j == 0 ? 3.0f : 4.0f));
    }
  }
}

TEST_CASE("the exponential epsilon schedule multiplies by eps_decay per env step down to eps_end",
          "[agents][policy]") {
  agents::DqnConfig c;
  c.eps_schedule = agents::EpsilonSchedule::exponential;
  c.eps_decay = 0.999f;
  c.eps_end = 0.01f;
  const agents::EpsilonGreedy exploration(c, 2);
  CHECK(exploration.epsilon(0) == Approx(1.0));
  CHECK(exploration.epsilon(1000) == Approx(std::pow(0.999, 1000)).epsilon(1e-4));
  CHECK(exploration.epsilon(4602) > 0.01f);
  CHECK(exploration.epsilon(4700) == Approx(0.01));
  CHECK(exploration.epsilon(1'000'000) == Approx(0.01));
}

TEST_CASE("a policy preprocesses raw observations with its input scaler before its net", "[agents][policy][input]") {
  auto agent = agents::make_agent({"ddpg", 2, agents::ActionSpace::box({-1.0f}, {1.0f}), {}, 6});
  auto policy = agent->make_policy(1);
  agents::InputConfig ranges;
  ranges.obs_scaling = agents::ObsScaling::range;
  ranges.obs_low = {0.0, -5e6};
  ranges.obs_high = {1000.0, 5e6};
  const agents::InputScaler scaler(ranges, 2);
  agents::ActorSlot stream;
  const std::vector<std::vector<double>> raw = {{0.0, -5e6}, {250.0, 1e6}, {900.0, 4e6}};
  std::vector<float> unscaled_actions;
  for (const auto& obs : raw) unscaled_actions.push_back(policy->act({.obs = obs, .explore = false, .env_steps = 0}, stream).continuous[0]);
  policy->set_input_scaler(&scaler);
  int differs = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const std::vector<float> scaled = scaler.scale(raw[i]);
    const agents::Action from_raw = policy->act({.obs = raw[i], .explore = false, .env_steps = 0}, stream);
    const agents::Action from_scaled =
        policy->act_preprocessed(Eigen::Map<const nn::Matrix>(scaled.data(), 1, 2), false, 0).front();
    CHECK(from_raw.continuous == from_scaled.continuous);
    differs += from_raw.continuous[0] != unscaled_actions[i];
  }
  CHECK(differs == 3);  // unscaled, the same rows meet the net as other inputs
}

TEST_CASE("bootstrap_truncated false stores a time-limit end as terminal", "[agents]") {
  for (const bool bootstrap : {true, false}) {
    INFO("bootstrap_truncated " << bootstrap);
    agents::DqnConfig c;
    c.learning_starts = 8;
    c.batch = 8;
    c.bootstrap_truncated = bootstrap;
    agents::DqnAgent agent("dqn", c, 3, agents::ActionSpace::discrete(2), 1);
    const std::vector<float> obs = {0.1f, 0.2f, 0.3f};
    for (int t = 0; t < 8; ++t) agent.observe({obs, agents::Action{0, {}}, 1.0f, obs, false, true});
    agent.train_due();
    CHECK(agent.last_batch().not_terminal.sum() == (bootstrap ? 8.0f : 0.0f));
  }
}
