// One learning session: an agent, the policy snapshot actions come from, the actor
// streams that feed it (service/actor_streams.h), and its episode bookkeeping.
//
// Threads: the network thread owns the actor streams and writes the bookkeeping; the
// agent is touched only under learn_mutex (by the learner thread in async mode, inline in
// sync mode, by the checkpoint writer for a snapshot); the policy only under policy_mutex.
// Actions therefore always come from a whole published snapshot, never from weights being
// written. Nothing the network thread calls waits for a learner's turn: it queues
// transitions, reads the statistics the learner publishes, and asks before queueing
// whether there is room.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/agent_factory.h"
#include "agents/input_scaler.h"
#include "agents/scaled_feed.h"
#include "proto/value.h"
#include "service/actor_streams.h"

namespace tcrl::service {

// A transition as a client sent it: raw observations and reward, before the session's
// input scaling.
// A transition as the plant sent it, and as the nets see it (agents/scaled_feed.h).
using RawTransition = agents::RawTransition;
using PendingTransition = agents::ScaledTransition;

struct SessionInfo {
  std::string id;
  std::string name;
  agents::AgentSpec spec;  // algo, obs_dim, action space, settings, seed
  std::string owner;       // the Z85 public key of the CURVE client that created it; empty without CURVE
};

// The layout snapshot() writes, the checkpoint format (service/checkpoint.h).
constexpr std::uint64_t kCheckpointFormat = agents::kFormatScalingWarmup;

// A consistent copy of a session for a checkpoint: the bookkeeping as JSON and the
// learning state as bytes, taken at one instant between two gradient steps.
struct SessionSnapshot {
  std::string metadata_json;
  std::string state;
  std::int64_t env_steps = 0;
  std::int64_t gradient_steps = 0;
};

// What the session's checkpoint writes did, for stats and the periodic checkpoints.
struct CheckpointStatus {
  std::optional<std::chrono::system_clock::time_point> written_at;  // the last good checkpoint
  std::int64_t env_steps = -1;  // what it held
  std::int64_t gradient_steps = -1;
  std::string path;
  std::string error;  // the last attempt's, when it failed; cleared by a good one
  std::optional<std::chrono::system_clock::time_point> failed_at;
};

// What the learner publishes for stats: read without waiting for its turn.
struct PublishedStats {
  agents::AgentStats agent;
  bool nets_finite = true;  // false once a net holds inf or NaN
  // Exponential averages of the losses over gradient steps (time constant
  // kLossSmoothingSteps), sampled at each publication: one step's loss is noise.
  double smoothed_td_loss = 0.0;
  double smoothed_tc_loss = 0.0;
  bool losses_sampled = false;  // since this server started the session
  static constexpr double kLossSmoothingSteps = 100.0;
};

// One finished episode, as stats' history reports it.
struct EpisodeRecord {
  double episode_return = 0.0;
  std::int64_t length = 0;      // its transitions
  std::int64_t env_steps = -1;  // the session's env steps when it ended; -1: unknown (restored from format < 5)
  double time = 0.0;            // Unix seconds when it ended; 0: unknown
  std::string actor;            // the actor stream it ran on
};

// What a transition that ends an episode carries besides itself.
// Env and gradient steps per second over the last minute, from samples the network
// thread takes about once a second (network thread only).
class StepRates {
 public:
  void sample(double unix_time, std::int64_t env_steps, std::int64_t gradient_steps);
  // Zero until two samples a second or more apart.
  double env_steps_per_second() const;
  double gradient_steps_per_second() const;

 private:
  struct Sample {
    double time;
    std::int64_t env_steps;
    std::int64_t gradient_steps;
  };
  double per_second(std::int64_t Sample::*count) const;

  static constexpr double kWindowSeconds = 60.0;
  std::deque<Sample> samples_;
};

// One setting a configure changed, as text (the effective config's, before and after).
struct SettingChange {
  std::string name;
  std::string from;
  std::string to;
};

// One configure op, as stats and the checkpoint keep it.
struct ConfigChange {
  double time = 0.0;           // Unix seconds
  std::int64_t env_steps = 0;  // the session's env steps then
  std::string client;          // the name of the CURVE key that asked (its certificate's); empty without CURVE
  std::vector<SettingChange> changes;
};

// The episode bookkeeping in brief, readable from any thread.
struct EpisodeSummary {
  std::int64_t episodes = 0;
  std::optional<double> last_return;
  std::optional<double> mean_return_100;  // of the last 100 (or fewer) kept returns
};

class Session final : public StreamTarget {
 public:
  // Kept episodes (history()); older ones are still counted in episodes().
  static constexpr std::size_t kMaxReturns = 10000;
  // Kept configure ops (config_changes()), the latest.
  static constexpr std::size_t kMaxConfigChanges = 100;

  // Throws agents::ConfigError on a bad spec.
  explicit Session(SessionInfo info);

  // Checkpoint contents. snapshot() waits for the learner's current gradient step (never
  // for its turn), observes the queued transitions so nothing received is lost, and copies
  // the bookkeeping and the learning state. Not for the network thread.
  SessionSnapshot snapshot();
  // Restores what snapshot() took, in the layout of in.format() (before format 3, sessions
  // had no input scaling state). Throws std::runtime_error when it does not fit.
  void load_state(nn::StateReader& in, const std::string& metadata);

  // How it was created or restored; configure does not change it (see effective_config()).
  const SessionInfo& info() const { return info_; }
  // Every setting of the agent as it is now (configure changes the live ones), defaults
  // included, by name, as text (what --show-config prints). Any thread.
  std::vector<std::pair<std::string, std::string>> effective_config() const;

  // The configure op: changes live settings (agents/live_settings.h; `learning` switches
  // learning off or on). Checks every name and value first and throws agents::ConfigError
  // changing nothing. Waits for the learner's current gradient step, like snapshot(), so
  // not for the network thread when a checkpoint writer runs. The policy acts with the new
  // exploration at once; the change is logged and kept (config_changes(), checkpoints).
  ConfigChange configure(const agents::Settings& changes, const std::string& client_name);
  // What configure checks first, changing nothing: the names (agents::check_live_settings)
  // and the values on top of the current config. Throws agents::ConfigError. Any thread.
  void check_configure(const agents::Settings& changes) const;
  // The last kMaxConfigChanges configure ops, oldest first. Any thread.
  std::vector<ConfigChange> config_changes() const;

  // Checkpoint bookkeeping, set by whoever writes or reads the session's checkpoints; any
  // thread.
  void record_checkpoint(const SessionSnapshot& snapshot, const std::string& path);
  void record_checkpoint_failure(const std::string& error);
  void record_restore(std::chrono::system_clock::time_point written_at, const std::string& path);
  CheckpointStatus checkpoint_status() const;
  // True when it learned anything (a transition, a gradient step) since its last good
  // checkpoint, or has none.
  bool changed_since_checkpoint() const;
  // The estimated allocation, for the server's memory limits: the agent's
  // (agents::estimated_memory_bytes) plus the actor streams and the act op's row streams.
  // Any thread (the restorer admits sessions while the network thread serves).
  std::size_t memory_bytes() const;
  // What one more actor stream, or one more act row stream, adds to memory_bytes().
  std::size_t actor_stream_bytes() const;
  std::size_t act_stream_bytes() const;
  std::size_t act_streams() const { return act_streams_.size(); }

  // Input scaling (agents/input_scaler.h, agents/scaled_feed.h), network thread. The
  // largest raw observation value the session takes; bad_field naming field when a reward
  // times reward_scale is beyond the core's range.
  double max_raw_obs() const { return feed_.scaler().max_raw_obs(); }
  void check_reward(double raw, const std::string& field) const;
  // What the session said of its inputs (auto scaling decided, a signal far from order 1
  // on an unscaled session), newest last, and how many times it said something.
  const std::string& input_warning() const { return input_warning_; }
  int input_warnings() const { return input_warnings_; }
  const agents::InputScaler& input_scaler() const { return feed_.scaler(); }
  // Transitions of the warm-up held until the input statistics hold.
  std::size_t held_transitions() const { return feed_.held(); }

  // Acting from the current snapshot on raw observations (network thread).
  agents::Action act(std::span<const double> obs, bool explore, agents::ExplorationState& stream) override;
  // The act op: row i explores with the session's i-th act stream (DDPG: an OU process of
  // its own that persists across calls); restart_noise restarts those streams first.
  std::vector<agents::Action> act_batch(const std::vector<double>& rows, std::size_t n_rows, bool explore,
                                        bool restart_noise);
  // An episode starts at obs (raw): the running scaling counts it, the stream's noise restarts.
  void begin_episode(std::span<const double> obs, agents::ExplorationState& stream) override;
  // Calls read with the published policy (its preprocessing and acting nets), which holds
  // still meanwhile; network thread.
  void read_policy(const std::function<void(const agents::Policy&)>& read);

  // Async: how many more transitions the learner's queue takes before it holds max_lag.
  // When that is fewer than wanted, the session remembers that someone waits and calls the
  // room listener as soon as the learner takes one. Sync: unlimited.
  std::size_t room(std::size_t max_lag, bool sync, std::size_t wanted = 1);
  // Hands a transition to learning: counts its next_obs into the running scaling, scales it,
  // and learns it inline (sync) or queues it for the learner (async; the caller checked
  // room()). During the input warm-up it is held, and at its end every held one goes on. A transition that ends an episode carries its return, recorded with it so a
  // snapshot never sees one without the other.
  void learn(const RawTransition& transition, bool sync, std::optional<EpisodeEnd> episode_end) override;
  void learn(const RawTransition& transition, bool sync) { learn(transition, sync, std::nullopt); }
  // Called (on the learner's or the writer's thread) when queue space opens for a waiter.
  void set_room_listener(std::function<void()> listener) { room_listener_ = std::move(listener); }

  // Learner thread: runs the gradient steps owed, observing queued transitions one at a
  // time as the steps they owe are done, up to max_steps, and stops early at the next step
  // boundary when stop is set or a snapshot is wanted. Publishes the policy and the stats.
  // Returns at once, with nothing done and more false, while another learner thread or a
  // snapshot holds the session: that holder reports what is left.
  struct Turn {
    std::int64_t steps = 0;
    bool more = false;  // transitions queued or gradient steps owed
  };
  Turn learn_pending(std::int64_t max_steps, const std::atomic<bool>& stop);

  PublishedStats published_stats() const;
  std::int64_t env_steps() const { return env_steps_.load(); }
  std::size_t pending() const;

  // Network-thread bookkeeping.
  ActorStreams& streams() { return streams_; }
  std::int64_t episodes() const { return episodes_; }
  // The last kMaxReturns episodes, oldest first: the first is episode episodes() - size().
  const std::deque<EpisodeRecord>& history() const { return history_; }
  // Unix seconds the session was created (kept in checkpoints), and last fed or asked for
  // actions (step, observe, act); 0 when not known (restored from a format before 5).
  double created_at() const { return created_at_; }
  double last_active_at() const { return last_active_at_.load(); }
  void mark_active();
  StepRates& rates() { return rates_; }
  // Any thread (metrics): under the bookkeeping's lock, which the learner holds only briefly.
  EpisodeSummary episode_summary() const;

 private:
  void observe_locked(const PendingTransition& t);
  void record_episode_locked(EpisodeRecord record);
  // queue_mutex_ held: the feed's notice, if it has one, becomes the session's input warning (logged).
  void take_input_notice_locked();
  // learn_mutex_ held: the stats, and the acting weights when policy is set.
  void publish_locked(bool policy);
  // learn_mutex_ held: logs the target updates the TC gate refused, at most once a minute.
  void log_gate_locked(const agents::AgentStats& stats);
  std::string metadata_json(std::int64_t env_steps, std::int64_t episodes, const std::deque<EpisodeRecord>& history) const;

  // Holds learn_mutex_ for a snapshot or a configure: meanwhile the learner leaves its turn
  // at the next gradient step and skips this session.
  class LearnerPause {
   public:
    explicit LearnerPause(Session& session);
    ~LearnerPause();
    LearnerPause(const LearnerPause&) = delete;
    LearnerPause& operator=(const LearnerPause&) = delete;

   private:
    Session& session_;
    std::unique_lock<std::mutex> lock_;
  };

  SessionInfo info_;
  mutable std::mutex config_mutex_;  // effective_config_ and config_changes_
  std::vector<std::pair<std::string, std::string>> effective_config_;
  std::deque<ConfigChange> config_changes_;
  std::size_t memory_bytes_;
  std::mutex learn_mutex_;
  std::unique_ptr<agents::Agent> agent_;
  std::atomic<int> pauses_wanted_{0};  // LearnerPauses waiting for or holding learn_mutex_
  mutable std::mutex policy_mutex_;
  std::unique_ptr<agents::Policy> policy_;
  // The act op's, one per batch row: changed by the network thread under policy_mutex_.
  std::vector<agents::ExplorationState> act_streams_;
  mutable std::mutex stats_mutex_;
  PublishedStats published_;
  std::int64_t gate_skips_logged_ = 0;  // under learn_mutex_, as is the time of that log line
  std::chrono::steady_clock::time_point gate_logged_at_{};
  // Under queue_mutex_: the queue, and every write to the bookkeeping (env_steps_,
  // episodes_, history_) and to the input scaling, so a snapshot sees them agree. The
  // network thread, their only writer, reads them without it.
  mutable std::mutex queue_mutex_;
  std::deque<PendingTransition> queue_;
  bool room_wanted_ = false;
  std::function<void()> room_listener_;
  std::atomic<std::int64_t> env_steps_{0};
  std::int64_t episodes_ = 0;
  std::deque<EpisodeRecord> history_;
  double created_at_;
  std::atomic<double> last_active_at_;
  StepRates rates_;
  agents::ScaledFeed feed_;
  std::string input_warning_;
  int input_warnings_ = 0;
  ActorStreams streams_;
  mutable std::mutex checkpoint_mutex_;
  CheckpointStatus checkpoint_;
};

}  // namespace tcrl::service
