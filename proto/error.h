// Protocol error codes and the exception that carries one to an error reply.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace tcrl::proto {

// The codes of PROTOCOL.md, as sent in error.code.
namespace code {
inline constexpr const char* kBadMessage = "bad_message";        // not msgpack, not a map, stray frames
inline constexpr const char* kBadVersion = "bad_version";        // unknown major protocol version
inline constexpr const char* kUnknownOp = "unknown_op";
inline constexpr const char* kBadField = "bad_field";            // missing, mistyped, wrong size, NaN
inline constexpr const char* kUnknownSession = "unknown_session";
inline constexpr const char* kLimit = "limit";                   // a server limit was reached
inline constexpr const char* kUnauthorized = "unauthorized";
inline constexpr const char* kUnavailable = "unavailable";      // needs what the server lacks (save without a state dir)
inline constexpr const char* kInternal = "internal";
}  // namespace code

class ProtocolError : public std::runtime_error {
 public:
  // retry_after_ms: a hint sent as error.retry_after_ms, for a refusal that passes.
  ProtocolError(std::string code, const std::string& message, std::optional<std::int64_t> retry_after_ms = {})
      : std::runtime_error(message), code_(std::move(code)), retry_after_ms_(retry_after_ms) {}
  const std::string& code() const { return code_; }
  std::optional<std::int64_t> retry_after_ms() const { return retry_after_ms_; }

 private:
  std::string code_;
  std::optional<std::int64_t> retry_after_ms_;
};

}  // namespace tcrl::proto
