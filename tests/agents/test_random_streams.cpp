// Each use of randomness has its own stream, so paired runs differ only in what is compared.
#include <catch2/catch.hpp>

#include <set>

#include "agents/agent_factory.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"
#include "agents/random_streams.h"

using namespace tcrl;

namespace {

constexpr std::uint64_t kSeed = 17;

std::unique_ptr<agents::Agent> make(const std::string& algo) {
  const bool discrete = agents::find_algorithm(algo).first_kind() == agents::ActionKind::discrete;
  return agents::make_agent({algo, 3,
                             discrete ? agents::ActionSpace::discrete(2) : agents::ActionSpace::box({-2.0f}, {2.0f}),
                             {{"learning_starts", 32.0}, {"batch", 16.0}},
                             kSeed});
}

const agents::ReplayBatch& last_batch(const agents::Agent& agent) {
  if (const auto* dqn = dynamic_cast<const agents::DqnAgent*>(&agent)) return dqn->last_batch();
  return dynamic_cast<const agents::DdpgAgent&>(agent).last_batch();
}

// The same transitions for every agent (fixed actions, not the agents' own), one gradient
// step after each once learning starts; returns the buffer positions each step drew.
std::vector<std::vector<int>> minibatches(agents::Agent& agent, int n_steps) {
  nn::Rng data(99);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<std::vector<int>> drawn;
  std::vector<float> obs(3), next(3);
  for (auto& v : obs) v = u(data);
  for (int t = 0; drawn.size() < static_cast<std::size_t>(n_steps); ++t) {
    for (auto& v : next) v = u(data);
    const agents::Action action = agent.action_space().has_discrete() ? agents::Action{t % 2, {}}
                                                                      : agents::Action{-1, {u(data)}};
    agent.observe({obs, action, u(data), next, t % 23 == 22, false});
    if (agent.train_due() > 0) {
      const auto& index = last_batch(agent).index;
      drawn.emplace_back(index.data(), index.data() + index.size());
    }
    obs = next;
  }
  return drawn;
}

// The acting net's outputs on a few fixed observations: equal outputs mean equal weights.
std::vector<float> initial_outputs(const agents::Agent& agent) {
  auto policy = agent.make_policy(1);
  nn::Matrix obs(4, 3);
  obs << 0.1f, -0.2f, 0.3f, 1.0f, 0.5f, -1.0f, -0.7f, 0.0f, 0.2f, 0.9f, 0.9f, -0.4f;
  const nn::ConstMatrixMap y = dynamic_cast<agents::NetPolicy&>(*policy).net().forward(obs);
  return {y.data(), y.data() + y.size()};
}

}  // namespace

TEST_CASE("dqn and tc-dqn with one seed start from the same weights and draw the same minibatches",
          "[agents][streams]") {
  auto dqn = make("dqn"), tc_dqn = make("tc-dqn");
  CHECK(initial_outputs(*dqn) == initial_outputs(*tc_dqn));
  const auto a = minibatches(*dqn, 40), b = minibatches(*tc_dqn, 40);
  CHECK(a == b);
  CHECK(a.front() != a.back());  // the draws do move on from step to step
}

TEST_CASE("ddpg and tc-ddpg with one seed draw the same minibatches although tc-ddpg draws target noise",
          "[agents][streams]") {
  auto ddpg = make("ddpg"), tc_ddpg = make("tc-ddpg");
  CHECK(initial_outputs(*ddpg) == initial_outputs(*tc_ddpg));
  CHECK(minibatches(*ddpg, 40) == minibatches(*tc_ddpg, 40));
}

TEST_CASE("the streams of one seed differ from each other and from the next seed's", "[agents][streams]") {
  using agents::RandomStream;
  const std::vector<RandomStream> streams = {RandomStream::init, RandomStream::replay, RandomStream::exploration,
                                             RandomStream::target_noise};
  std::set<std::uint64_t> seeds;
  for (std::uint64_t seed : {0, 1, 2}) {
    for (RandomStream s : streams) seeds.insert(agents::stream_seed(seed, s));
  }
  CHECK(seeds.size() == 12);
  CHECK(agents::stream_seed(5, RandomStream::replay) == agents::stream_seed(5, RandomStream::replay));
}
