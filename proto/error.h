// Protocol error codes and the exception that carries one to an error reply.
#pragma once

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
  ProtocolError(std::string code, const std::string& message)
      : std::runtime_error(message), code_(std::move(code)) {}
  const std::string& code() const { return code_; }

 private:
  std::string code_;
};

}  // namespace tcrl::proto
