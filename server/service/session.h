// One learning session: who it is, and its three parts wired together: learning (the
// agent, its queue and its locks: service/session_learning.h), bookkeeping (episodes,
// rates, configure log, checkpoint status: service/session_book.h) and the actor streams
// that feed it (service/actor_streams.h). The checkpoint's metadata is a SessionRecord
// (service/session_record.h).
//
// Threads: the network thread owns the actor streams and the act op's row streams, feeds
// transitions and acts; a learner thread trains (async); the checkpoint writer snapshots and
// configures; any thread reads status(). The locks, and their order, are
// SessionLearning's; the book's lock is taken last.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "agents/agent_factory.h"
#include "service/actor_streams.h"
#include "service/session_book.h"
#include "service/session_learning.h"
#include "service/session_record.h"

namespace tcrl::service {

// A transition as the plant sent it, and as the nets see it (agents/scaled_feed.h).
using RawTransition = agents::RawTransition;

// A consistent copy of a session for a checkpoint: the record as JSON and the learning
// state as bytes, taken at one instant between two gradient steps.
struct SessionSnapshot {
  std::string metadata_json;
  std::string state;
  std::int64_t env_steps = 0;
  std::int64_t gradient_steps = 0;
  std::uint64_t revision = 0;  // the book's revision() when it was taken
};

// What stats and /metrics show of a session: its counters and episodes read together, the
// learner's last published statistics, the rates and the checkpoint status.
struct SessionStatus {
  std::int64_t env_steps = 0;
  PublishedStats learner;
  EpisodeSummary episodes;
  double env_steps_per_second = 0.0;
  double gradient_steps_per_second = 0.0;
  std::size_t actors = 0;   // actor streams
  std::size_t pending = 0;  // transitions the learner has not taken yet
  CheckpointStatus checkpoint;
  SessionCounters counters;
  KeptBest kept_best;
  ActTimes::Summary act_times;  // how long its acts took (a planning session's decisions)
};

class Session {
 public:
  // Throws agents::ConfigError on a bad spec.
  Session(SessionInfo info, LearnMode mode);

  // Checkpoint contents. snapshot() waits for the learner's current gradient step (never
  // for its turn), observes the queued transitions so nothing received is lost, and copies
  // the record and the learning state. Not for the network thread.
  SessionSnapshot snapshot();
  // Restores what snapshot() took, in the layout of in.format() (before format 3, sessions
  // had no input scaling state). Throws std::runtime_error when it does not fit.
  void load_state(nn::StateReader& in, const SessionRecord& record);

  // How it was created or restored; configure does not change it (see effective_config()).
  const SessionInfo& info() const { return info_; }
  LearnMode learn_mode() const { return learning_.mode(); }
  // Every setting of the agent as it is now (configure changes the live ones), defaults
  // included, by name, as text (what --show-config prints). Any thread.
  EffectiveConfig effective_config() const;

  // The configure op: changes live settings (agents/live_settings.h; `learning` switches
  // learning off or on). Checks every name and value first and throws agents::ConfigError
  // changing nothing. Waits for the learner's current gradient step, like snapshot(), so
  // not for the network thread when a checkpoint writer runs. The policy acts with the new
  // exploration at once; the change is logged and kept (the book's config_changes(),
  // checkpoints).
  ConfigChange configure(const agents::Settings& changes, const std::string& client_name);
  // The guard rails (service/guards.h): set at create; replaced by configure, which logs
  // and keeps the change like a setting's (name "guards", the old and new as JSON).
  GuardConfig guards() const;
  void set_guards(GuardConfig guards);
  ConfigChange configure_guards(GuardConfig guards, const std::string& client_name);
  // Evaluation rounds (a step's evaluation field) keep the best policy (service/session_learning.h).
  KeptBest kept_best() const { return learning_.kept_best(); }
  // Calls read with the kept best policy; false when none is kept. Network thread.
  bool read_best_policy(const std::function<void(const agents::Policy&)>& read) { return learning_.read_best(read); }
  // configure's rollback to the kept best: "acting" (the session acts with it while learning
  // goes on from its own nets), "learning" (the learner's acting nets take its weights, and
  // acting follows learning) or "off" (acting follows learning again). Logged and kept like a
  // setting's change (name "rollback"). Throws agents::ConfigError (field rollback) for another
  // value, or when no best policy is kept. Waits for the learner's gradient step, like configure.
  ConfigChange rollback(const std::string& to, const std::string& client_name);
  // What rollback checks first, changing nothing. Any thread.
  void check_rollback(const std::string& to) const;
  // The train_offline op: the session owes `steps` more gradient steps (each hybrid head),
  // trained from its replay buffer with no env steps: async, by the learner threads (the
  // caller wakes them); sync, by the network thread in slices between requests, while the
  // session's own steps and observes wait. Logged and kept like a configure (name
  // "train_offline"). Throws agents::ConfigError (field gradient_steps) while learning is
  // off, the replay buffer is empty, or more than SessionLearning::kMaxOwedGradientSteps
  // would be owed. Waits for the learner's gradient step.
  ConfigChange train_offline(std::int64_t steps, const std::string& client_name);
  // What train_offline checks first, with the reason a user can act on (the input warm-up
  // still holding the transitions). Network thread.
  void check_train_offline() const;
  // What configure checks first, changing nothing: the names (agents::check_live_settings)
  // and the values on top of the current config. Throws agents::ConfigError. Any thread.
  void check_configure(const agents::Settings& changes) const;

  // Checkpoint bookkeeping, set by whoever writes or reads the session's checkpoints; any
  // thread.
  void record_checkpoint(const SessionSnapshot& snapshot, const std::string& path);
  void record_restore(std::chrono::system_clock::time_point written_at, const std::string& path);
  // True when it learned anything (a transition, a gradient step) or changed otherwise (a
  // configure, an evaluation round, a new kept best: SessionBook::revision) since its last
  // good checkpoint, or has none.
  bool changed_since_checkpoint() const;
  // The estimated allocation, for the server's memory limits: the agent's
  // (agents::estimated_memory_bytes) plus the actor streams, the act op's row streams and the
  // policy copies (the kept best, the evaluation rounds').
  // Any thread (the restorer admits sessions while the network thread serves).
  std::size_t memory_bytes() const;
  // What one more actor stream, or one more act row's exploration noise, adds to memory_bytes().
  std::size_t actor_stream_bytes() const;
  std::size_t act_row_noise_bytes() const;
  std::size_t act_row_noises() const { return act_row_noise_count_.load(); }
  // What a copy of the acting policy adds to memory_bytes(): the kept best, or an evaluation
  // round's frozen policy.
  std::size_t policy_copy_bytes() const { return policy_copy_bytes_; }
  // The forecast a step may carry (the policy's: an mpc session with exogenous signals).
  agents::Policy::ForecastShape forecast_shape() const { return forecast_shape_; }

  // Input scaling (agents/input_scaler.h, agents/scaled_feed.h), network thread. The
  // largest raw observation value the session takes; bad_field naming field when a reward
  // times reward_scale is beyond the core's range.
  double max_raw_obs() const { return learning_.input_scaler().max_raw_obs(); }
  void check_reward(double raw, const std::string& field) const;
  // What the session said of its inputs (auto scaling decided, a signal far from order 1
  // on an unscaled session), newest last, and how many times it said something.
  const std::string& input_warning() const { return learning_.input_warning(); }
  int input_warnings() const { return learning_.input_warnings(); }
  const agents::InputScaler& input_scaler() const { return learning_.input_scaler(); }
  // Transitions of the warm-up held until the input statistics hold.
  std::size_t held_transitions() const { return learning_.held_transitions(); }

  // The step op, once ActorStreams::plan() passed it (network thread): the stream's
  // bookkeeping (ActorStreams::advance), then an episode begun or the transition learned
  // (async: queued; the caller checked queue_room()), then, unless the episode ended, the next
  // action from the current snapshot with the stream's exploration.
  StepOutcome step(StepRequest step, Clock::time_point now);
  // step() in its three parts, for a step whose action is computed off the network thread
  // (plans()). begin_step: the stream's bookkeeping and the transition learned (network
  // thread). step_action: the action, when the step needs one (advanced.needs_action()); any
  // thread, while every other request that could touch the session's streams waits (its
  // steps, observes and end_stream, behind the step in ParkedRequests). finish_step: the
  // guard rails and the stream's new state (network thread).
  struct StartedStep {
    StreamStep advanced;
    StepOutcome verdict;  // what the evaluation round said, the guards' flags
    StepRequest step;
  };
  StartedStep begin_step(StepRequest step, Clock::time_point now);
  agents::Action step_action(StartedStep& started);
  StepOutcome finish_step(StartedStep started, std::optional<agents::Action> action, Clock::time_point now);
  // Its acts are plans (mpc), long enough to compute off the network thread.
  bool plans() const;
  // The act op: row i explores with the session's i-th act row noise (DDPG: an OU process of
  // its own that persists across calls); restart_noise restarts those streams first. A
  // forecast (raw, as StepRequest's), steps_left and the incumbent's action (as
  // StepRequest's) go with one row.
  std::vector<agents::Action> act_batch(const std::vector<double>& rows, std::size_t n_rows, bool explore,
                                        bool restart_noise, std::span<const double> forecast = {},
                                        std::int64_t steps_left = 0, const agents::Action* incumbent = nullptr);
  // Calls read with the published policy (its preprocessing and acting nets), which holds
  // still meanwhile; network thread.
  void read_policy(const std::function<void(const agents::Policy&)>& read) { learning_.read_policy(read); }

  // Async: how many more transitions the learner's queue takes before it holds max_lag.
  // When that is fewer than wanted, the session remembers that someone waits and calls the
  // room listener as soon as the learner takes one. Sync: unlimited.
  std::size_t queue_room(std::size_t max_lag, std::size_t wanted = 1) { return learning_.queue_room(max_lag, wanted); }
  // Hands a transition to learning: counts its next_obs into the running scaling, scales it,
  // and learns it inline (sync) or queues it for the learner (async; the caller checked
  // queue_room()). During the input warm-up it is held, and at its end every held one goes on. A
  // transition that ends an episode carries its return, recorded with it so a snapshot
  // never sees one without the other.
  void learn(const RawTransition& transition, std::optional<EpisodeEnd> episode_end, const std::string& actor = {});
  void learn(const RawTransition& transition) { learn(transition, std::nullopt); }
  // An imported row of source (observe's source field), sent by import run import_id: counted
  // in the book's import_source with it, so a checkpoint holds both or neither.
  void learn_imported(const RawTransition& transition, const std::string& source, const std::string& import_id) {
    const SessionLearning::ImportTag tag{source, import_id};
    learning_.learn(transition, std::nullopt, {}, &tag);
  }
  // Called (on the learner's or the writer's thread) when queue space opens for a waiter.
  void set_room_listener(std::function<void()> listener) { learning_.set_room_listener(std::move(listener)); }

  // Learner thread (sync: the network thread, for offline steps): runs the gradient steps
  // owed, observing queued transitions one at a time as the steps they owe are done, for
  // about budget (at least one step), and stops early at the next step boundary when stop
  // is set or a snapshot is wanted. Publishes the policy and the stats. Returns at once,
  // with nothing done and more false, while another learner thread or a snapshot holds the
  // session: that holder reports what is left.
  using Turn = SessionLearning::Turn;
  Turn learn_pending(std::chrono::microseconds budget, const std::atomic<bool>& stop) {
    return learning_.learn_pending(budget, stop);
  }
  // Whether its gradient steps are long (SessionLearning::long_steps): the learner's lane.
  bool long_steps() const { return learning_.long_steps(); }
  // Sync: offline gradient steps are owed, to be paid between requests (learn_pending).
  bool owes_offline_steps() const { return learning_.owes_offline_steps(); }

  PublishedStats published_stats() const { return learning_.published_stats(); }
  std::int64_t env_steps() const { return learning_.env_steps(); }
  // What stats and /metrics show. Any thread.
  SessionStatus status() const;

  // Network thread.
  ActorStreams& streams() { return streams_; }
  // Episodes, rates, configure log, checkpoint status, times. Any thread.
  SessionBook& book() { return book_; }
  const SessionBook& book() const { return book_; }

 private:
  SessionInfo info_;
  mutable std::mutex config_mutex_;  // effective_config_, guards_
  EffectiveConfig effective_config_;
  GuardConfig guards_;
  void log_fallback(const std::string& actor, const std::string& why, Clock::time_point now);
  // An evaluation episode's step: its round's policy when it begins, its counts, and the
  // round's score and the best offered when it ends. Nothing is learned.
  void evaluate_step(const StepRequest& step, StreamStep& advanced, StepOutcome& verdict);
  Clock::time_point last_guard_log_{};  // network thread: the fallback's log lines are rate-limited
  int unlogged_fallbacks_ = 0;
  std::size_t policy_copy_bytes_ = 0;
  agents::Policy::ForecastShape forecast_shape_;  // a copy of the acting policy: the kept best's, a round's
  std::atomic<bool> kept_best_held_{false};
  std::size_t memory_bytes_;
  SessionBook book_;
  SessionLearning learning_;  // records episodes in book_
  // The act op's stream states, one per batch row: network thread only.
  std::vector<agents::ActorSlot> act_row_noise_;
  std::atomic<std::size_t> act_row_noise_count_{0};  // act_row_noise_.size(), for memory_bytes() on any thread
  ActorStreams streams_;
};

}  // namespace tcrl::service
