// A step or an act whose action a learner thread computes: a planning session's
// (Session::plans()), whose plan may take 100 ms, so the network thread answers every other
// client meanwhile.
// The network thread begins the step (its transition learned) and parks it at the front of
// the session's waiting requests (service/parked_requests.h), so the session's later steps,
// observes and end_stream wait behind it; the job sets the action, or why there is none,
// then done, and wakes the network thread, which finishes the step and answers it. An act
// waits in the same queue, and its job starts when it reaches the front.
#pragma once

#include <atomic>
#include <exception>
#include <optional>
#include <vector>

#include "agents/action.h"
#include "service/session.h"

namespace tcrl::service {

struct PlannedStep {
  Session::StartedStep started;
  ActorStreams::Plan stream_plan;  // what ActorStreams::plan() said, for the reply and the log
  int input_warnings = 0;          // the session's count before the step, for the reply
  // Set by the job before done.
  std::optional<agents::Action> action;
  std::exception_ptr error;
  std::atomic<bool> done{false};
};

// An act's request, validated, and what its job computes.
struct PlannedAct {
  std::vector<double> rows;  // the observations, one after another (one observation: a batch of one)
  bool batch = false;        // sent as a batch: answered as one
  bool explore = true, restart_noise = false, unguarded = false;
  std::vector<double> forecast;
  std::int64_t steps_left = 0;
  std::optional<agents::Action> incumbent;
  bool started = false;  // its job was handed to the learner (on the network thread)
  // Set by the job before done.
  std::vector<agents::Action> actions;
  std::exception_ptr error;
  std::atomic<bool> done{false};
};

}  // namespace tcrl::service
