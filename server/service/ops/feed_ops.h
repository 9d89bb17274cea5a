// The ops that feed a session and take its actions: act, step and observe.
#pragma once

#include "service/ops/op_context.h"

namespace tcrl::service::ops {

// Actions for one observation or a batch; explores unless told not to.
OpResult act(OpContext& context, Request& request);
// One env step of an actor stream: the transition it completes is learned, and the next
// action is the reply. Parked when the session's learner queue is full; a planning
// session's step (with the async learner) is parked while a learner thread plans its action.
OpResult step(OpContext& context, Request& request);
// A parked step, run again now that there may be room.
OpResult resume_step(OpContext& context, ParkedRequest& parked);
// A step whose plan a learner thread computes: its reply once the plan is done, none before.
OpResult finish_planned_step(OpContext& context, ParkedRequest& parked);
// A planning session's parked act: its job started when it reaches the front of the
// session's waiting requests, answered when the job is done.
OpResult resume_planned_act(OpContext& context, ParkedRequest& parked);
// Transitions from elsewhere (another controller, a log): all validated, then learned.
OpResult observe(OpContext& context, Request& request);
// Queues as many of a parked observe's transitions as there is room for; the reply once all are.
OpResult queue_transitions(OpContext& context, Session& session, ParkedRequest& parked);

}  // namespace tcrl::service::ops
