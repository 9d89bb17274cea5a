// The ops that manage sessions: create, list, configure, train_offline, save, export,
// end_stream, close.
#pragma once

#include "service/ops/op_context.h"

namespace tcrl::service::ops {

OpResult create(OpContext& context, Request& request);
// The sessions the client may reach, and those still being restored.
OpResult list(OpContext& context, Request& request);
// Live settings (agents/live_settings.h): checked here; applied and checkpointed by the
// writer when there is one, at once otherwise.
OpResult configure(OpContext& context, Request& request);
// Offline passes over the replay buffer (Session::train_offline), applied like a configure.
OpResult train_offline(OpContext& context, Request& request);
OpResult save(OpContext& context, Request& request);
OpResult export_policy(OpContext& context, Request& request);
OpResult end_stream(OpContext& context, Request& request);
OpResult close(OpContext& context, Request& request);

}  // namespace tcrl::service::ops
