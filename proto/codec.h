// msgpack <-> Value. The only C++ code in tcrl that includes msgpack.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "proto/value.h"

namespace tcrl::proto {

// Nesting deeper than this is refused (a hostile message cannot exhaust the stack).
inline constexpr std::size_t kMaxDepth = 32;

// Decodes exactly one msgpack value filling all of bytes. Throws ProtocolError
// (bad_message) on malformed data, trailing bytes, non-string or repeated map keys, integers beyond
// int64, ext types or nesting deeper than kMaxDepth; (limit) when bytes exceed max_bytes.
Value decode(std::string_view bytes, std::size_t max_bytes);

// Encodes a value; doubles as float64, integers in their shortest form.
std::string encode(const Value& value);

}  // namespace tcrl::proto
