// What a session counts beside its env steps and episodes, in one place: the steps learned
// with the plant's applied action, what the guard rails did, and the evaluation rounds.
// The book holds one SessionCounters (service/session_book.h); the checkpoint's record and
// stats' status each hold a copy of the whole. A new counter is a field here, its
// increment in the book, its JSON below and its renderings in stats and metrics.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "service/guards.h"

namespace tcrl::service {

// Steps whose transition was learned with the action the plant received (a step's
// applied_action: shadow mode, a guard, an operator), and of those, how many the session's
// own proposal agreed with (the same discrete choice, each continuous value within 5 % of
// its range).
struct AppliedActions {
  std::int64_t steps = 0;
  std::int64_t agreed = 0;
};

// One evaluation round (a step's `evaluation` field): consecutive greedy episodes of one
// actor stream, all acting with the policy as it was when the round began, and not learned
// from. Its score is the mean of their returns.
struct EvaluationRound {
  double mean_return = 0.0;
  int episodes = 0;
  std::int64_t env_steps = 0;       // the session's env steps when the round began: the policy's age
  std::int64_t gradient_steps = 0;  // and its gradient steps then
  double time = 0.0;                // Unix seconds the round ended
  std::string actor;
};

// What the evaluation episodes did: rounds ended and abandoned (a training episode began on
// the stream before the round's last episode), their episodes and env steps (counted apart
// from the session's learned env steps), and the last round.
struct EvaluationCounts {
  std::int64_t rounds = 0;
  std::int64_t abandoned_rounds = 0;
  std::int64_t episodes = 0;
  std::int64_t env_steps = 0;
  std::optional<EvaluationRound> last;
};

struct SessionCounters {
  AppliedActions applied_actions;  // zeros in a checkpoint written before tcrl 1.0
  GuardCounts guards;
  EvaluationCounts evaluation;  // none before format 8
};

// The counters into a checkpoint's metadata, under the keys "applied_actions",
// "guard_counts" and "evaluation", each left out while it is all zeros.
void write_counters(nlohmann::json& metadata, const SessionCounters& counters);
// The counters of a checkpoint's metadata (zeros for a key it lacks), checked as if they
// came from the network against the session's env_steps: throws std::runtime_error when
// they are impossible (and nlohmann::json's exceptions when a field is missing or mistyped).
SessionCounters read_counters(const nlohmann::json& metadata, std::int64_t env_steps);

// A round as the checkpoint writes it, and read back and checked.
nlohmann::json round_json(const EvaluationRound& round);
EvaluationRound round_from_json(const nlohmann::json& json, std::int64_t env_steps);

}  // namespace tcrl::service
