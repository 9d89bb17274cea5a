// A decoded message as JSON, for reports and for the test vectors in proto/vectors/.
// Maps, arrays and scalars map one to one; a bin becomes {"$bin_f32": [values]}, its bytes
// read as little-endian float32 (the only bin the protocol defines).
#pragma once

#include <nlohmann/json.hpp>

#include "proto/value.h"

namespace tcrl::proto {

nlohmann::json to_json(const Value& v);
// Plain JSON (no bins) as a Value, for replies that carry JSON the server keeps.
Value from_json(const nlohmann::json& json);

}  // namespace tcrl::proto
