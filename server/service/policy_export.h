// A session's greedy policy as data, for the export op: the input scaling (frozen as it is
// now), the acting net's layers, and how its output becomes an action. The Python package
// writes it as the portable tcrl-policy file and as ONNX (docs/EXPORT.md), and runs it
// with numpy alone.
#pragma once

#include "proto/value.h"
#include "service/session.h"

namespace tcrl::service {

// {"format": "tcrl-policy", "version": 1, "algo", "obs_dim", "action", "inputs", "layers",
// "output"}; weights and biases as bins of little-endian float32.
proto::Map export_policy(Session& session);

}  // namespace tcrl::service
