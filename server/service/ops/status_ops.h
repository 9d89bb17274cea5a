// The ops that report: hello (the server, its ops and limits) and stats (one session).
#pragma once

#include "service/ops/op_context.h"

namespace tcrl::service::ops {

OpResult hello(OpContext& context, Request& request);
OpResult stats(OpContext& context, Request& request);

}  // namespace tcrl::service::ops
