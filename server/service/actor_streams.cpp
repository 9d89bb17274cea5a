#include "service/actor_streams.h"

#include <algorithm>

#include "proto/error.h"

namespace tcrl::service {

namespace {

// Connections a stream remembers having stepped it (for telling each of them, once, how many
// of the stream's steps the session holds).
constexpr std::size_t kConnectionsSeen = 8;

// The step another connection than the stream's sends: the next of the stream's numbering.
bool continues(const StepRequest& step, const ActorStream& stream) {
  return !step.reset && step.seq && stream.last_seq && *step.seq == *stream.last_seq + 1;
}

// An episode begins on stream: an evaluation one goes on with the stream's round, or begins
// a new round when there is none open of that size; a training one abandons an open round.
void start_evaluation(ActorStream& stream, std::optional<int> episodes, StreamStep& advanced) {
  const bool open = stream.round && stream.round->done < stream.round->episodes;
  stream.evaluating = episodes.has_value();
  if (!episodes) {
    advanced.round_abandoned = open;
    stream.round.reset();
    return;
  }
  if (!open || stream.round->episodes != *episodes) {
    advanced.round_abandoned = open;
    stream.round.emplace();
    stream.round->episodes = *episodes;
    advanced.round_starts = true;
  }
  advanced.evaluation = &*stream.round;
}

}  // namespace

ActorStreams::Plan ActorStreams::plan(const StepRequest& step, Clock::time_point now) const {
  Plan plan;
  const auto it = streams_.find(step.actor);
  plan.new_stream = it == streams_.end();
  if (plan.new_stream) {
    plan.starts_episode = true;
  } else {
    const ActorStream& stream = it->second;
    // A retry of the stream's last numbered step gets its answer again, whatever the
    // stream's state now (an episode it started may need a reward from the next step).
    if (step.seq && stream.last_seq && *step.seq == *stream.last_seq && step.obs == stream.last_obs) {
      plan.repeated = &stream.last_outcome;
      return plan;
    }
    if (step.connection != stream.connection && !continues(step, stream)) {
      if (!step.reset) {
        const std::string when =
            stream.taken_over
                ? " (another connection started an episode on it " +
                      std::to_string(std::chrono::duration_cast<std::chrono::seconds>(now - *stream.taken_over).count()) +
                      " s ago)"
                : "";
        throw proto::ProtocolError(proto::code::kBadField,
                                   "actor \"" + step.actor + "\" is being stepped by another connection" + when +
                                       ": two env processes may be using this actor name. Give each process its own "
                                       "(--actor NAME, or actor= in Python); a restarted process starts with reset");
      }
      plan.takes_over = true;
    }
    plan.starts_episode = step.reset || !stream.prev_obs;
    if (step.seq && stream.last_seq && *step.seq <= *stream.last_seq && !step.reset) {
      throw proto::ProtocolError(proto::code::kBadField,
                                 "seq " + std::to_string(*step.seq) + " is not after actor \"" + step.actor +
                                     "\"'s last step (seq " + std::to_string(*stream.last_seq) +
                                     "): a retry must repeat its step exactly, and a restarted client starts "
                                     "with reset");
    }
  }
  if (plan.starts_episode && step.applied_action) {
    throw proto::ProtocolError(proto::code::kBadField,
                               "applied_action is the action the plant received after the previous step, and an "
                               "episode's first step has none before it: send it with the next step");
  }
  if (!plan.starts_episode && !step.applied_action && it != streams_.end() && it->second.fallback_pending) {
    throw proto::ProtocolError(proto::code::kBadField,
                               "applied_action is missing: the previous reply was a fallback, so the plant's own "
                               "controller acted, and this step must say what it applied");
  }
  if (!plan.starts_episode && !step.reward) {
    throw proto::ProtocolError(proto::code::kBadField,
                               "reward is missing: a step that does not start an episode carries the previous "
                               "action's reward");
  }
  return plan;
}

StreamStep ActorStreams::advance(const StepRequest& step, Clock::time_point now) {
  ActorStream& stream = streams_[step.actor];
  if (stream.index == 0) stream.index = ++streams_begun_;
  size_ = streams_.size();
  stream.last_step = now;
  StreamStep advanced;
  advanced.actor_state = &stream.actor_state;
  advanced.guard = &stream.guard;
  if (!stream.connection.empty() && stream.connection != step.connection && step.reset) {
    stream.taken_over = now;
    advanced.actor_warning = "actor \"" + step.actor +
                             "\" was stepped by another connection until now, and its episode there ends here. If "
                             "that was another process, give each process its own actor name (--actor NAME, or "
                             "actor= in Python)";
  }
  stream.connection = step.connection;
  auto& seen = stream.connections_seen;
  if (std::find(seen.begin(), seen.end(), step.connection) == seen.end()) {
    advanced.first_from_connection = true;
    seen.push_back(step.connection);
    if (seen.size() > kConnectionsSeen) seen.erase(seen.begin());
  }
  stream.fallback_pending = false;
  if (step.reset || !stream.prev_obs) {
    stream.episode_return = 0.0;
    stream.episode_length = 0;
    advanced.starts_episode = true;
    start_episode(stream.guard);
    start_evaluation(stream, step.evaluation, advanced);
    return advanced;
  }
  if (stream.evaluating) advanced.evaluation = &*stream.round;
  stream.episode_return += *step.reward;
  ++stream.episode_length;
  if (step.applied_action) advanced.proposed = stream.prev_action;
  advanced.transition = agents::RawTransition{*stream.prev_obs, step.applied_action.value_or(stream.prev_action),
                                              *step.reward, step.obs, step.terminated, step.truncated,
                                              stream.index};
  note_applied(stream.guard, advanced.transition->action);
  if (step.terminated || step.truncated) {
    advanced.episode_end = EpisodeEnd{stream.episode_return, stream.episode_length, step.actor};
    stream.prev_obs.reset();
    if (advanced.evaluation) {
      StreamEvaluation& round = *advanced.evaluation;
      ++round.done;
      round.return_sum += stream.episode_return;
      advanced.round_ends = round.done == round.episodes;
    }
  }
  return advanced;
}

StepOutcome ActorStreams::finish(StepRequest step, const StreamStep& advanced, std::optional<agents::Action> action,
                                 StepOutcome outcome_flags) {
  ActorStream& stream = streams_.at(step.actor);
  StepOutcome outcome;
  outcome.actor_warning = advanced.actor_warning;
  outcome.first_from_connection = advanced.first_from_connection;
  outcome.fallback = outcome_flags.fallback && action.has_value();
  outcome.guarded = outcome_flags.guarded && action.has_value();
  stream.fallback_pending = outcome.fallback;
  outcome.evaluation = outcome_flags.evaluation;
  if (advanced.episode_end) {
    outcome.episode_return = advanced.episode_end->episode_return;
    outcome.episode_length = advanced.episode_end->length;
  }
  if (action) {
    stream.prev_action = *action;
    outcome.action = std::move(action);
  }
  if (step.seq) {
    stream.last_seq = step.seq;
    stream.last_obs = step.obs;
    stream.last_outcome = outcome;
  }
  if (outcome.action) stream.prev_obs = std::move(step.obs);
  return outcome;
}

std::vector<std::string> ActorStreams::expire_idle(Clock::duration idle, Clock::time_point now) {
  std::vector<std::string> expired;
  for (auto it = streams_.begin(); it != streams_.end();) {
    if (now - it->second.last_step > idle) {
      expired.push_back(it->first);
      it = streams_.erase(it);
    } else {
      ++it;
    }
  }
  size_ = streams_.size();
  return expired;
}

bool ActorStreams::end(const std::string& actor) {
  const bool ended = streams_.erase(actor) > 0;
  size_ = streams_.size();
  return ended;
}

}  // namespace tcrl::service
