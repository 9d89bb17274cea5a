// The learning half of a session: its online-learning core (agent, input feed, acting
// policy: agents/online_learner.h), the queue of transitions its learner has not taken
// yet, and the statistics the learner publishes.
//
// Threads and locks. The network thread feeds transitions and acts; with an async learner
// a learner thread trains in turns (learn_pending); the checkpoint writer pauses learning
// for a snapshot or a configure. Four locks, always taken in this order:
//   learn_mutex_  the agent: the learner's turn, a pause, a sync session's inline learning;
//   queue_mutex_  the queue, the input feed and env_steps_, and (through the book's own
//                 lock, taken inside it) every episode recorded, so a snapshot sees the
//                 scaling, the transitions and the bookkeeping agree;
//   policy_mutex_ the acting policy: actions always come from a whole published snapshot;
//   record_mutex_ the kept best's record and the acts' times, which stats reads without
//                 waiting for an act;
//   stats_mutex_  the published statistics.
// Nothing the network thread calls waits for a learner's turn: it queues transitions,
// reads the published statistics, and asks before queueing whether there is room.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agents/agent_factory.h"
#include "agents/frozen_policy.h"
#include "agents/online_learner.h"
#include "service/act_times.h"
#include "service/session_book.h"

namespace tcrl::service {

// How a session learns, fixed when it is built: inline, as each transition arrives
// (`tcrl-server --learner sync`, exactly repeatable), or by the server's learner threads,
// from a queue (async).
enum class LearnMode { sync, async };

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
  double gradient_step_seconds = 0.0;  // a moving average of its steps' times; 0 before the first here
  const char* lane = "short-step";     // who trains it: the learner's "short-step" or "long-step" lane, or "sync"
};

// The learning state of a snapshot: the agent, the policy's generators and the input
// feed, as one blob (service/sized_state.h).
struct LearningSnapshot {
  std::string state;
  std::int64_t env_steps = 0;
  std::int64_t gradient_steps = 0;
};

class SessionLearning {
 public:
  // id names the session in log lines. Episodes are recorded in book. Throws
  // agents::ConfigError on a bad spec.
  SessionLearning(const agents::AgentSpec& spec, LearnMode mode, std::string id, SessionBook& book);

  LearnMode mode() const { return mode_; }

  // Acting on raw observations (network thread), from the published policy.
  // The context's env_steps is the session's own.
  agents::Action act(agents::ActContext context, agents::ActorSlot& stream);
  std::vector<agents::Action> act_batch(const std::vector<double>& rows, std::size_t n_rows, bool explore,
                                        std::span<agents::ActorSlot> streams);
  // An episode starts at obs (raw): the running scaling counts it, the stream's state restarts.
  void begin_episode(std::span<const double> obs, agents::ActorSlot& stream);
  // Calls read with the acting policy (the kept best while it acts), which holds still meanwhile.
  void read_policy(const std::function<void(const agents::Policy&)>& read);

  // Evaluation rounds and the kept best policy; network thread. freeze_policy() copies the
  // learned policy as it acts now (agents/frozen_policy.h), for a round to act with.
  std::unique_ptr<agents::FrozenPolicy> freeze_policy();
  // A round that policy acted in ended: it is kept when its mean return beats the kept
  // best's, or none is kept. Returns whether it was.
  bool offer_best(std::unique_ptr<agents::FrozenPolicy> policy, const EvaluationRound& round);
  KeptBest kept_best() const;
  // Calls read with the kept best policy; false, without calling it, when none is kept.
  bool read_best(const std::function<void(const agents::Policy&)>& read);
  // configure's rollback. act_with_best: the session acts with the kept best (on) or with
  // what it learns (off), while learning goes on from its own nets. With learning paused,
  // restore_best: the learner's acting nets and their targets take the kept best's weights
  // (the rest, a critic, stays), and acting follows learning again. Both need a kept best.
  void act_with_best(bool on);

  // Input scaling, network thread (see Session).
  const agents::InputScaler& input_scaler() const { return core_.feed().scaler(); }
  std::size_t held_transitions() const { return core_.feed().held(); }
  const std::string& input_warning() const { return input_warning_; }
  int input_warnings() const { return input_warnings_; }

  // Async: how many more transitions the queue takes before it holds max_lag. When that is
  // fewer than wanted, remembers that someone waits and calls the room listener as soon as
  // the learner takes one. Sync: unlimited, but none while offline steps are owed (then the
  // listener is called once they are paid).
  std::size_t queue_room(std::size_t max_lag, std::size_t wanted);
  // Called (on the learner's or the writer's thread) when queue space opens for a waiter.
  void set_room_listener(std::function<void()> listener) { room_listener_ = std::move(listener); }
  // Counts a transition into the scaling and scales it; sync: learns it at once, async:
  // queues it (the caller checked queue_room()). An episode's end is recorded in the book with it,
  // at the env steps and time it ends, and so is the transition in its actor stream's count
  // (none for observe's), or in its import source's (an imported row).
  struct ImportTag {
    const std::string& source;
    const std::string& import_id;
  };
  void learn(const agents::RawTransition& transition, std::optional<EpisodeRecord> episode_end,
             const std::string& actor = {}, const ImportTag* imported = nullptr);

  // Learner thread (sync: the network thread, between requests): see Session::learn_pending.
  struct Turn {
    std::int64_t steps = 0;
    bool more = false;  // transitions queued or gradient steps owed
  };
  Turn learn_pending(std::chrono::microseconds budget, const std::atomic<bool>& stop);
  // Whether one gradient step is long (over kLongStep, measured; before the first, guessed
  // from the nets' size): such a session trains in the learner's long-step lane.
  static constexpr std::chrono::milliseconds kLongStep{5};
  bool long_steps() const { return long_steps_.load(); }
  // Sync: gradient steps owed that no transition brought (train_offline's), paid between
  // requests by learn_pending; the session's steps and observes wait for them.
  bool owes_offline_steps() const { return owes_offline_.load(); }
  // train_offline: steps more gradient steps owed, in all at most kMaxOwedGradientSteps.
  // Async, the learner threads run them; sync, the network thread between requests. With
  // learning paused (pause is this session's). Throws agents::ConfigError (field
  // gradient_steps) when learning is off, the replay buffer is empty or the total would pass
  // the bound. Returns the steps owed now.
  static constexpr std::int64_t kMaxOwedGradientSteps = 100'000'000;
  class Pause;
  std::int64_t owe_offline_steps(const Pause& pause, std::int64_t steps);

  PublishedStats published_stats() const;
  // How long the acts took (step, act and evaluation acts of the acting policy): a planning
  // session's decision time.
  ActTimes::Summary act_times() const;
  std::int64_t env_steps() const { return env_steps_.load(); }
  // The env steps, the queue's length and the book's episode summary, read together (under
  // the queue's lock, as episodes are recorded), so they agree.
  struct Counts {
    std::int64_t env_steps = 0;
    std::size_t pending = 0;
    EpisodeSummary episodes;
  };
  Counts counts() const;

  // Holds learn_mutex_: the learner leaves its turn at the next gradient step and skips
  // this session until the pause ends. For a configure, or a snapshot.
  class Pause {
   public:
    explicit Pause(SessionLearning& learning);
    ~Pause();
    Pause(const Pause&) = delete;
    Pause& operator=(const Pause&) = delete;
    agents::Agent& agent() { return learning_.core_.agent(); }
    // Publishes the acting nets (with their exploration) and the statistics.
    void publish() { learning_.publish_locked(true); }
    void restore_best() { learning_.restore_best_locked(); }

   private:
    SessionLearning& learning_;
    std::unique_lock<std::mutex> lock_;
  };

  // With learning paused (pause is this session's): observes the queued transitions so
  // nothing received is lost, and copies the learning state; fills the record's env steps
  // and, at the same instant, its bookkeeping half (SessionBook::fill).
  LearningSnapshot snapshot(const Pause& pause, SessionRecord& record);
  // Restores what snapshot() took (format in.format()) and the record's counters and
  // bookkeeping. Throws std::runtime_error when it does not fit.
  void load_state(nn::StateReader& in, const SessionRecord& record);

 private:
  // queue_mutex_ held: the feed's notice, if it has one, becomes the input warning (logged).
  void take_input_notice_locked();
  // learn_mutex_ held: the stats, and the acting weights when policy is set.
  void publish_locked(bool policy);
  // learn_mutex_ held: see restore_best.
  void restore_best_locked();
  const char* lane_name() const;
  // learn_mutex_ held: one gradient step took seconds; moves the session between the lanes.
  void time_step(double seconds);
  // learn_mutex_ held: logs the target updates the TC gate refused, at most once a minute.
  void log_gate_locked(const agents::AgentStats& stats);

  const LearnMode mode_;
  const std::string id_;
  SessionBook& book_;
  std::mutex learn_mutex_;
  std::atomic<int> pauses_wanted_{0};  // Pauses waiting for or holding learn_mutex_
  mutable std::mutex queue_mutex_;
  agents::OnlineLearner core_;  // its agent under learn_mutex_, feed under queue_mutex_, policy under policy_mutex_
  std::deque<agents::ScaledTransition> queue_;
  bool room_wanted_ = false;  // under queue_mutex_
  std::atomic<bool> long_steps_{false};
  double step_seconds_ = 0.0;  // under learn_mutex_: a moving average of the gradient steps' times
  std::atomic<bool> owes_offline_{false};  // sync only
  std::function<void()> room_listener_;
  std::atomic<std::int64_t> env_steps_{0};  // written under queue_mutex_
  std::string input_warning_;               // under queue_mutex_; the network thread reads it without
  int input_warnings_ = 0;
  mutable std::mutex policy_mutex_;    // also the kept best:
  std::unique_ptr<agents::FrozenPolicy> best_;
  KeptBest best_record_;               // written under policy_mutex_ and record_mutex_, read under either
  mutable std::mutex record_mutex_;    // so stats never waits for an act (a plan can take 100 ms)
  ActTimes act_times_;                 // under record_mutex_
  mutable std::mutex stats_mutex_;
  PublishedStats published_;
  std::int64_t gate_skips_logged_ = 0;  // under learn_mutex_, as is the time of that log line
  std::chrono::steady_clock::time_point gate_logged_at_{};
};

}  // namespace tcrl::service
