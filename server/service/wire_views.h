// How the service's values look on the wire, in one place: actions both ways, action
// spaces, a session's learning stats, inputs, checkpoint status, description, episodes and
// configure changes. The ops and the policy export render with these, so a value has one
// wire form wherever it is sent.
#pragma once

#include <cstdint>
#include <string>

#include "agents/action.h"
#include "proto/value.h"
#include "service/session.h"

namespace tcrl::service {

// An integer (discrete), an array (box), or {"discrete": k, "continuous": [...]} (hybrid).
proto::Value action_value(const agents::Action& action);
// The action a transition carries, checked against the session's space; field names it
// in the error. Throws proto::ProtocolError (bad_field).
agents::Action parse_action(const proto::Value& value, const agents::ActionSpace& space, const std::string& field);
// The action space as create takes it: {"n": k}, {"low": [...], "high": [...]}, or both.
proto::Value action_space_value(const agents::ActionSpace& space);

// The learner's published figures: gradient and target steps, losses, replay, exploration.
proto::Map stats_fields(const PublishedStats& published);
// How the session scales its inputs (as configured, and what applies now), its warm-up,
// and the running statistics when it keeps them.
proto::Value inputs_value(const agents::InputScaler& scaler, std::size_t held_transitions);
// When the last good checkpoint was written (Unix seconds) and what it held; the last
// failure's reason and time while no good one has followed it; unsaved: the session has
// changed since.
proto::Value checkpoint_value(const CheckpointStatus& status, bool unsaved);
// What a session is, for stats and list: how it was made and when it was last used.
void add_description(proto::Map& fields, const Session& session);
// One history entry; env_steps and time are null when not known (restored from format < 5).
proto::Value episode_value(std::int64_t episode, const EpisodeRecord& record);
// One configure op: when, at which env step, by whom (with CURVE: the key's name), and
// each setting's old and new value.
proto::Map config_change_fields(const ConfigChange& change);
// A step's reply: the next action, or the episode's end (its return and length, and no
// action); repeated when it answers a retry again; actor_warning when it took its stream
// over from another connection.
proto::Map step_reply(const StepOutcome& outcome, bool repeated);
// stats' evaluation: {"rounds", "abandoned_rounds", "episodes", "env_steps", "last", "best",
// "acting"}; a round is {"mean_return", "episodes", "env_steps", "gradient_steps", "time",
// "actor"}, and last and best are nil before the first.
proto::Value evaluation_value(const EvaluationCounts& counts, const KeptBest& kept);

// Bytes of an act reply for rows actions, at most.
std::size_t act_reply_bytes(std::size_t rows, const agents::ActionSpace& space);

}  // namespace tcrl::service
