// Reply bodies. Every reply the server sends is built here: a msgpack map with v, id and
// ok, and never larger than the server's reply limit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "proto/value.h"

namespace tcrl::service {

// {"v", "id", "ok": true, fields...}; a `limit` error instead when it would exceed max_bytes.
std::string ok_reply(const proto::Value& id, proto::Map fields, std::size_t max_bytes = SIZE_MAX);

// {"v", "id", "ok": false, "error": {"code", "message", extra...}}
std::string error_reply(const proto::Value& id, const std::string& code, const std::string& message,
                        proto::Map extra = {});

}  // namespace tcrl::service
