// Guard rails of a session on a live plant: limits on the actions it answers, tighter than
// its action space, and safe ranges of the observation outside which the plant's own
// controller takes over (the fallback).
//
//   action_low, action_high    per continuous dimension: a proposal outside is clamped in
//   max_change                 per continuous dimension: the most a value may move in a step
//                              (inside the bounds, which win when the last value was outside)
//   discrete_low, discrete_high  the discrete choices allowed (indices, inclusive)
//   min_steps_between_changes  a discrete choice is held at least this many steps
//   safe_ranges                [{"obs": i, "low": a, "high": b}]: raw observation values
//   fallback_hold_steps        steps the fallback goes on after the observation is back in range
//
// A step's action passes through guard(): while an observation is outside its safe range
// (and for the hold after), the step answers "fallback" and the client applies its
// incumbent, sending that as the next step's applied_action; otherwise the proposal is
// brought inside the limits, and what the plant receives is what the transition stores.
// The rate limits follow what the plant last received: the guarded action, or the
// applied_action a client sent. Set at create, replaced by configure, kept in checkpoints.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/action.h"

namespace tcrl::service {

struct SafeRange {
  int obs = 0;  // index into the raw observation
  double low = 0, high = 0;
};

struct GuardConfig {
  std::vector<float> action_low, action_high, max_change;  // empty: none
  std::optional<int> discrete_low, discrete_high;
  int min_steps_between_changes = 0;
  std::vector<SafeRange> safe_ranges;
  int fallback_hold_steps = 0;

  bool empty() const;
};

// Reads guards as JSON (the wire's map, or a checkpoint's), checked against the session's
// observation size and action space. Throws std::invalid_argument naming the field.
GuardConfig parse_guards(const nlohmann::json& guards, int obs_dim, const agents::ActionSpace& space);
nlohmann::json guards_json(const GuardConfig& guards);

// One actor stream's part: what the plant last received, and the fallback's hold.
struct GuardState {
  std::optional<agents::Action> last_applied;
  int steps_since_discrete_change = 0;  // steps last_applied's discrete choice has been applied in a row
  int hold_remaining = 0;
  bool in_fallback = false;
};

struct GuardDecision {
  agents::Action action;  // to apply: the proposal within the limits (the proposal itself on a fallback)
  bool fallback = false;  // the plant's own controller acts this step
  bool entered_fallback = false;
  bool clipped = false;   // a continuous value was brought inside action_low/high or max_change
  bool held = false;      // a discrete change came sooner than min_steps_between_changes
  bool limited = false;   // a discrete choice was outside discrete_low/high
  std::string why;        // on entering the fallback: which observation left which range
};

GuardDecision guard(const GuardConfig& guards, GuardState& state, const std::vector<double>& raw_obs,
                    agents::Action proposal);
// The same for an action with no stream behind it (the act op): the bounds and the safe
// ranges; the rate limits and the fallback's hold need a stream's last step, so none apply.
// On a fallback the action is inside the bounds too.
GuardDecision guard_without_stream(const GuardConfig& guards, const std::vector<double>& raw_obs,
                                   agents::Action proposal);
// What the plant received on the previous step (the guarded action, or the step's
// applied_action): noted once per step, before guard() decides the next.
void note_applied(GuardState& state, const agents::Action& applied);
// An episode starts: no action before it.
void start_episode(GuardState& state);

// What a session's guards did, counted since it was created (kept in checkpoints).
struct GuardCounts {
  std::int64_t clipped = 0;         // steps whose continuous values were brought inside a limit
  std::int64_t held = 0;            // discrete changes held back or out-of-range choices limited
  std::int64_t fallback_steps = 0;  // steps answered "fallback"
  std::int64_t fallbacks = 0;       // times the fallback began
};

}  // namespace tcrl::service
