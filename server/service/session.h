// One learning session: an agent, the policy snapshot actions come from, the actor
// streams that feed it, and its episode bookkeeping.
//
// Threads: the network thread owns the actor streams and the bookkeeping; the agent is
// touched only under learn_mutex (by the learner thread in async mode, inline in sync
// mode); the policy only under policy_mutex. Actions therefore always come from a whole
// published snapshot, never from weights being written.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/agent_factory.h"
#include "value.h"

namespace tcrl::service {

// A transition waiting for the learner.
struct PendingTransition {
  std::vector<float> obs;
  agents::Action action;
  float reward = 0.0f;
  std::vector<float> next_obs;
  bool terminated = false;
  bool truncated = false;
};

// Per actor stream (one env process): what the next step needs to form a transition.
struct ActorStream {
  std::optional<std::vector<float>> prev_obs;  // none between episodes
  agents::Action prev_action;
  agents::ExplorationState exploration;
  double episode_return = 0.0;
  std::int64_t episode_length = 0;
  // The last step that carried a seq: a retry of it (same seq, same obs) gets this reply
  // again instead of being applied twice.
  std::optional<std::int64_t> last_seq;
  std::vector<float> last_obs;
  proto::Map last_reply;
};

struct SessionInfo {
  std::string id;
  std::string name;
  agents::AgentSpec spec;  // algo, obs_dim, action space, settings, seed
};

class Session {
 public:
  // Kept returns; older episodes are still counted in episodes().
  static constexpr std::size_t kMaxReturns = 10000;

  // Throws agents::ConfigError on a bad spec.
  explicit Session(SessionInfo info);

  // Checkpoint contents: the bookkeeping as JSON, the learning state as binary. Queued
  // transitions are observed first, so nothing received is lost.
  std::string metadata_json();
  void save_state(nn::StateWriter& out);
  // Restores what save_state wrote, with the bookkeeping of metadata_json. Throws
  // std::runtime_error when it does not fit.
  void load_state(nn::StateReader& in, const std::string& metadata);

  const SessionInfo& info() const { return info_; }
  // The agent's estimated allocation (agents::estimated_memory_bytes), for the server's budget.
  std::size_t memory_bytes() const { return memory_bytes_; }

  // Acting from the current snapshot (network thread).
  agents::Action act(std::span<const float> obs, bool explore, agents::ExplorationState& stream);
  // The act op: row i explores with the session's i-th act stream (DDPG: an OU process of
  // its own that persists across calls); restart_noise restarts those streams first.
  std::vector<agents::Action> act_batch(const std::vector<float>& rows, std::size_t n_rows, bool explore,
                                        bool restart_noise);
  void begin_episode(agents::ExplorationState& stream);

  // Hands a transition to learning: inline (sync) or to the learner's queue (async).
  void learn(PendingTransition transition, bool sync);
  // Network thread, async: waits while more than max_lag transitions wait for the learner.
  void wait_for_learner(std::size_t max_lag);

  // Learner thread: runs the gradient steps owed, observing queued transitions one at a
  // time as the steps they owe are done, up to max_steps; then publishes the policy.
  // Returns the gradient steps run.
  std::int64_t learn_pending(std::int64_t max_steps);
  // Observes every queued transition without training (before a checkpoint).
  void observe_all_pending();
  // True when transitions are queued or gradient steps are owed.
  bool has_work();

  agents::AgentStats agent_stats();
  std::int64_t env_steps() const { return env_steps_.load(); }
  std::size_t pending();

  // Network-thread bookkeeping.
  std::map<std::string, ActorStream>& actors() { return actors_; }
  void record_episode(double episode_return);
  std::int64_t episodes() const { return episodes_; }
  const std::deque<double>& returns() const { return returns_; }

 private:
  void observe_locked(const PendingTransition& t);

  SessionInfo info_;
  std::size_t memory_bytes_;
  std::mutex learn_mutex_;
  std::unique_ptr<agents::Agent> agent_;
  std::mutex policy_mutex_;
  std::unique_ptr<agents::Policy> policy_;
  std::vector<agents::ExplorationState> act_streams_;  // the act op's, one per batch row; under policy_mutex_
  std::mutex queue_mutex_;
  std::condition_variable queue_space_;
  std::deque<PendingTransition> queue_;
  std::atomic<std::int64_t> env_steps_{0};
  std::map<std::string, ActorStream> actors_;
  std::int64_t episodes_ = 0;
  std::deque<double> returns_;
};

}  // namespace tcrl::service
