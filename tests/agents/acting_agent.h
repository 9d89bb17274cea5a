// An agent that acts as a session runs it: through a policy of its own making, published
// into after every training, with one actor stream. For the agent tests.
#pragma once

#include <memory>
#include <random>
#include <span>
#include <vector>

#include "agents/agent.h"

namespace tcrl::testing {

class ActingAgent {
 public:
  explicit ActingAgent(agents::Agent& agent, std::uint64_t policy_seed = 1)
      : agent_(agent), policy_(agent.make_policy(policy_seed)) {}

  agents::Action act(std::span<const float> obs, bool explore) {
    const std::vector<double> raw(obs.begin(), obs.end());
    return policy_->act({.obs = raw, .explore = explore, .env_steps = agent_.stats().env_steps}, stream_);
  }
  void begin_episode() { policy_->begin_episode(stream_); }
  // Observes the transition, trains what is due, and publishes when it trained.
  void learn(const agents::Transition& t) {
    agent_.observe(t);
    if (agent_.train_due() > 0) agent_.publish(*policy_);
  }
  agents::Policy& policy() { return *policy_; }

 private:
  agents::Agent& agent_;
  std::unique_ptr<agents::Policy> policy_;
  agents::ActorSlot stream_;
};

// Feeds n random transitions (uniform in [-1, 1], an episode end every 17) through an
// ActingAgent, training what is due.
inline void feed(agents::Agent& agent, int n, std::uint64_t seed) {
  nn::Rng rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  ActingAgent actor(agent);
  actor.begin_episode();
  std::vector<float> obs(agent.obs_dim()), next(agent.obs_dim());
  for (auto& v : obs) v = u(rng);
  for (int t = 0; t < n; ++t) {
    const agents::Action a = actor.act(obs, true);
    for (auto& v : next) v = u(rng);
    actor.learn({obs, a, u(rng), next, t % 17 == 16, false});
    obs = next;
  }
}

// Every weight and bias of a net, in parameter order.
inline std::vector<float> weights(const nn::Mlp& net) {
  std::vector<float> out;
  for (const nn::Parameter* p : net.parameters()) out.insert(out.end(), p->value.data(), p->value.data() + p->value.size());
  return out;
}

}  // namespace tcrl::testing
