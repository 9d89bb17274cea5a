// What one act sees, and what an actor stream keeps between acts. Every policy acts from
// an ActContext; the per-stream state it needs (a DDPG actor's noise process, a planner's
// last plan) is an ActorState of its own kind, which the policy makes and resets
// (agents/policy.h). The server holds one ActorSlot per actor stream and per act row
// (service/actor_streams.h); tcrl-train holds one for its stream and one for evaluation.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "agents/action.h"

namespace tcrl::agents {

struct ActContext {
  std::span<const double> obs = {};    // one raw observation, obs_dim values
  std::span<const double> ahead = {};  // raw forecast of the exogenous signals, row-major; empty: none
  bool explore = true;            // the exploration applies
  std::int64_t env_steps = 0;     // transitions seen so far: drives the exploration schedules
  // The plant's own controller's action for this observation, when the caller knows it: a
  // planning policy rolls it out among its candidates; the others ignore it.
  const Action* incumbent = nullptr;
  // The actions the episode has left, this one included, when the plant ends it at a known
  // step (a day's end); 0: not known. A planning policy plans no further.
  std::int64_t steps_left = 0;
};

// How many steps a plan of `horizon` covers when the episode has steps_left actions left
// (0: not known): no further than the episode's end.
inline int plan_steps(int horizon, std::int64_t steps_left) {
  return steps_left > 0 && steps_left < horizon ? static_cast<int>(steps_left) : horizon;
}

// A stream's state between acts. Only the policy that made it reads it.
class ActorState {
 public:
  virtual ~ActorState() = default;
};

// A stream's place for its state: empty until the stream first acts or starts an episode,
// when the acting policy fills it.
using ActorSlot = std::unique_ptr<ActorState>;

}  // namespace tcrl::agents
