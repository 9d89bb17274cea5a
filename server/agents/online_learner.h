// Learning online from a plant's steps, in the one order both tcrl-train and a server
// session keep: every raw observation counts into the input statistics; a transition is
// scaled with the statistics of its moment (held raw through the warm-up,
// agents/scaled_feed.h); the agent observes it and trains the gradient steps it owes; when
// it trained, it publishes its acting nets into the policy, which acts through the same
// input scaling. So a run in process and one through `tcrl-server --learner sync` take the
// same actions by construction.
//
// No locks: tcrl-train calls it from its one thread; a session (service/session_learning.h)
// calls it under its locks, and with an async learner it queues what scale() returns and
// its learner thread observes and trains in turns.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "agents/agent.h"
#include "agents/policy.h"
#include "agents/scaled_feed.h"

namespace tcrl::agents {

class OnlineLearner {
 public:
  // The policy explores with a generator seeded from seed's exploration stream
  // (agents/random_streams.h). Throws ConfigError as ScaledFeed does.
  OnlineLearner(std::unique_ptr<Agent> agent, std::uint64_t seed);
  OnlineLearner(const OnlineLearner&) = delete;  // the policy points at the feed's scaler
  OnlineLearner& operator=(const OnlineLearner&) = delete;

  Agent& agent() { return *agent_; }
  const Agent& agent() const { return *agent_; }
  Policy& policy() { return *policy_; }
  const Policy& policy() const { return *policy_; }
  ScaledFeed& feed() { return feed_; }
  const ScaledFeed& feed() const { return feed_; }

  // An episode starts at obs (raw): the statistics count it, the stream's noise restarts.
  void begin_episode(std::span<const double> obs, ActorSlot& stream);

  // What learn() did: transitions the agent observed, gradient steps it trained.
  struct Learned {
    std::size_t observed = 0;
    std::int64_t trained = 0;
  };
  // One transition, learned at once: scaled, observed (with any the warm-up held), the
  // gradient steps owed trained, the policy published when it trained.
  Learned learn(const RawTransition& raw);

  // The halves of learn() for a learner on another thread: scale() counts and scales (what
  // it returns goes to observe() later, in order); observe() stores one; publish() copies
  // the acting nets into the policy.
  std::vector<ScaledTransition> scale(const RawTransition& raw) { return feed_.add(raw); }
  void observe(const ScaledTransition& t);
  void publish() { agent_->publish(*policy_); }

 private:
  std::unique_ptr<Agent> agent_;
  ScaledFeed feed_;
  std::unique_ptr<Policy> policy_;
};

}  // namespace tcrl::agents
