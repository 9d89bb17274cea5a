// A session's greedy policy as data, for the export op: the input scaling (frozen as it is
// now), the acting net's layers, and how its output becomes an action. The Python package
// writes it as the portable tcrl-policy file and as ONNX (docs/EXPORT.md), and runs it
// with numpy alone.
#pragma once

#include "proto/value.h"
#include "service/session.h"

namespace tcrl::service {

// {"format": "tcrl-policy", "version": 1, "algo", "obs_dim", "action", "inputs", "layers",
// "output"}; weights and biases as bins of little-endian float32. The acting policy, or with
// best the kept best one (then with "evaluation": its round); throws proto::ProtocolError
// (bad_field) when none is kept.
proto::Map export_policy(Session& session, bool best = false);

}  // namespace tcrl::service
