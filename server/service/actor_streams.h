// The actor streams of one session: one per env process that steps it. A stream turns
// the steps it is sent into transitions: it keeps the previous observation and action,
// the episode's return and length, and its last numbered step's outcome, so that a retry
// is answered again instead of applied twice. Bookkeeping only: it says what a step did,
// and the session learns and acts (Session::step).
//
// A stream belongs to the connection that stepped it last. Another connection may go on
// with it only by retrying its last step or sending the next one in its numbering (a
// client that reconnected), or by starting an episode (a restarted client; its reply
// warns that the stream was someone else's). Any other step from another connection is
// refused: two processes stepping one actor name would splice their plants' observations.
//
// Network thread only, but size(), which any thread may read (for the memory limits).
// Times are passed in, so expiry can be tested without waiting.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "agents/action.h"
#include "agents/frozen_policy.h"
#include "agents/policy.h"
#include "agents/scaled_feed.h"
#include "service/guards.h"
#include "service/session_record.h"

namespace tcrl::service {

using Clock = std::chrono::steady_clock;

// The end of an episode, recorded with the transition that ends it.
struct EpisodeEnd {
  double episode_return = 0.0;
  std::int64_t length = 0;
  std::string actor;
};

// A step request's fields, all read and checked before anything changes.
struct StepRequest {
  std::string connection;  // who sent it (the ROUTER routing id)
  std::string actor;
  std::vector<double> obs;  // raw, as sent
  bool reset = false;
  bool explore = true;
  std::optional<std::int64_t> seq;
  std::optional<double> reward;  // raw; required unless the step starts an episode
  bool terminated = false;
  bool truncated = false;
  // The action the plant received after the previous step, when it was not the session's
  // own proposal (shadow mode: the incumbent's; a guard's or an operator's): the
  // transition is learned with it.
  std::optional<agents::Action> applied_action;
  // On an episode's first step: the episode is an evaluation one, of a round of this many
  // (greedy with the round's frozen policy, not learned from). Later steps' value is ignored.
  std::optional<int> evaluation;
  // The exogenous signals' forecast, raw, row after row (row k: k + 1 steps ahead); empty: none.
  std::vector<double> forecast;
  // The actions the episode has left, this one included (the plant truncates it then); 0: not known.
  std::int64_t steps_left = 0;
  // The plant's own controller's action for obs, for a planning session to weigh (its
  // planner rolls it out among its candidates).
  std::optional<agents::Action> incumbent_action;
};

// A frozen policy an evaluation round holds, counted while it lives (ActorStreams::policies_held).
class HeldPolicy {
 public:
  HeldPolicy() = default;
  HeldPolicy(std::unique_ptr<agents::FrozenPolicy> policy, std::atomic<std::size_t>& count)
      : policy_(std::move(policy)), count_(&count) {
    ++*count_;
  }
  HeldPolicy(HeldPolicy&& other) noexcept
      : policy_(std::move(other.policy_)), count_(std::exchange(other.count_, nullptr)) {}
  HeldPolicy& operator=(HeldPolicy&& other) noexcept {
    if (this != &other) {
      drop();
      policy_ = std::move(other.policy_);
      count_ = std::exchange(other.count_, nullptr);
    }
    return *this;
  }
  ~HeldPolicy() { drop(); }
  agents::FrozenPolicy* operator->() const { return policy_.get(); }
  std::unique_ptr<agents::FrozenPolicy> release() {
    drop();
    return std::move(policy_);
  }

 private:
  void drop() {
    if (count_ != nullptr) --*count_;
    count_ = nullptr;
  }
  std::unique_ptr<agents::FrozenPolicy> policy_;
  std::atomic<std::size_t>* count_ = nullptr;
};

// A stream's evaluation round: its consecutive evaluation episodes, acting with one frozen
// policy taken when the round began (the session sets it). Bookkeeping here; the session
// scores a round that ended and offers its policy as the best.
struct StreamEvaluation {
  int episodes = 0;  // in the round
  int done = 0;      // ended so far
  double return_sum = 0.0;
  HeldPolicy policy;
  EvaluationRound round;  // its age (env and gradient steps) when it began
};

// What a step's evaluation episode says in the reply when it ends.
struct EvaluationOutcome {
  int episode = 0;   // of the round, from 1
  int episodes = 0;  // in the round
  std::optional<double> mean_return;  // when the round ended with this episode
  bool kept = false;                  // and its policy is now the kept best
};

// What advance() did to a step's stream, for its session to carry out before finish():
// begin an episode on the step's observation, or learn the transition it formed; then, unless
// the episode ended, act on the observation with the stream's actor state.
struct StreamStep {
  bool starts_episode = false;
  std::optional<agents::RawTransition> transition;  // when it does not start an episode
  std::optional<EpisodeEnd> episode_end;            // with the transition that ends one
  agents::ActorSlot* actor_state = nullptr;         // the stream's, valid until finish()
  GuardState* guard = nullptr;                      // the stream's guard-rail state, valid until finish()
  std::string actor_warning;                        // the step took the stream over from another connection
  bool first_from_connection = false;               // no earlier step of the stream came from this connection
  std::optional<agents::Action> proposed;           // with an applied action: what the session had proposed
  StreamEvaluation* evaluation = nullptr;  // the stream's round, when this is an evaluation episode's step
  bool round_starts = false;               // this step begins that round: it needs its policy
  bool round_ends = false;                 // this step ends the round's last episode
  bool round_abandoned = false;            // a training episode begins before the stream's round ended
  bool needs_action() const { return !episode_end; }
};

// What a step answers: the next action, or the end of the episode.
struct StepOutcome {
  std::optional<agents::Action> action;  // none when the step ended the episode
  std::optional<double> episode_return;  // with episode_length, when it ended the episode
  std::int64_t episode_length = 0;
  std::string actor_warning;  // the step took the stream over from another connection
  bool first_from_connection = false;  // the stream's first step from this connection (a restart's loss is told then)
  bool fallback = false;      // the plant's own controller acts: the next step says what it applied
  bool guarded = false;       // the action was brought inside the session's limits
  std::optional<EvaluationOutcome> evaluation;  // the step ended an evaluation episode
};

// One env process's stream: what its next step needs to form a transition.
struct ActorStream {
  std::uint32_t index = 0;  // its transitions' stream (agents::RawTransition): from 1, never reused
  std::optional<std::vector<double>> prev_obs;  // raw; none between episodes
  agents::Action prev_action;
  agents::ActorSlot actor_state;  // what its policy keeps between acts (a DDPG actor's noise)
  GuardState guard;
  bool fallback_pending = false;  // the last reply was a fallback: the next step must carry applied_action
  std::optional<StreamEvaluation> round;  // the last evaluation round, until a training episode begins
  bool evaluating = false;                // the current episode is one of round's
  double episode_return = 0.0;
  std::int64_t episode_length = 0;
  // The last step that carried a seq, and what it answered.
  std::optional<std::int64_t> last_seq;
  std::vector<double> last_obs;
  StepOutcome last_outcome;
  Clock::time_point last_step;  // for --actor-idle-seconds
  std::string connection;       // the one that stepped it last
  std::optional<Clock::time_point> taken_over;  // when another connection last took it with a reset
  std::vector<std::string> connections_seen;    // the last few that stepped it, newest last
};

class ActorStreams {
 public:
  // What a step would do, found before anything changes.
  struct Plan {
    const StepOutcome* repeated = nullptr;  // a retry of the stream's last numbered step: answer this again
    bool new_stream = false;
    bool starts_episode = false;  // then it learns nothing and needs no room in the learner's queue
    bool takes_over = false;      // from another connection, by starting an episode
  };
  // Throws proto::ProtocolError (bad_field) for a step that does not follow its stream's
  // last one (seq), lacks the reward it owes, carries an applied action on an episode's
  // first step (there was no action before it) or lacks the one a fallback asked for, or
  // comes from another connection than the stream's without continuing it (see above).
  Plan plan(const StepRequest& step, Clock::time_point now) const;

  // A planned step, in two halves around the session's learning and acting (Session::step).
  // advance() applies it to its stream (made when new): starts an episode, or forms the
  // transition from the previous step and adds the reward to the episode's. finish() keeps
  // the action the session chose (none when the episode ended) and returns the answer.
  StreamStep advance(const StepRequest& step, Clock::time_point now);
  // outcome_flags carries the guards' verdict (fallback, guarded) into the answer.
  StepOutcome finish(StepRequest step, const StreamStep& advanced, std::optional<agents::Action> action,
                     StepOutcome outcome_flags = {});

  // Drops the streams whose last step is more than idle before now; returns their names.
  std::vector<std::string> expire_idle(Clock::duration idle, Clock::time_point now);
  // Drops a stream; false when there was none of that name.
  bool end(const std::string& actor);
  std::size_t size() const { return size_.load(); }
  // An evaluation round's policy, counted while a stream holds it; how many are held. Any thread.
  HeldPolicy hold(std::unique_ptr<agents::FrozenPolicy> policy) { return {std::move(policy), policies_held_}; }
  std::size_t policies_held() const { return policies_held_.load(); }

 private:
  std::atomic<std::size_t> policies_held_{0};  // before streams_, whose rounds count in it
  std::map<std::string, ActorStream> streams_;
  std::atomic<std::size_t> size_{0};  // streams_.size(), kept for readers on other threads
  std::uint32_t streams_begun_ = 0;   // the last index given (agents::RawTransition::stream)
};

}  // namespace tcrl::service
