// A request/reply client for tcrl-server with ZeroMQ's Lazy Pirate pattern: each request
// waits at most timeout_ms for its reply; on a timeout the socket is closed, reopened and
// the request sent again, up to `retries` times, so a server restart pauses the client.
// Delivery is at least once: a retried request may reach the server twice (step requests
// carry a seq so that the server answers a repeat without applying it again). A request
// answered `unavailable` with a retry hint (a session the restarted server is still
// restoring) was not applied: it is sent again after the hint, for up to a minute.
// With CURVE keys every connection is encrypted and authenticated; a server that refuses
// the handshake is reported at once (ConnectionRefused), not retried.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <zmq.hpp>

#include "clients/net/handshake_monitor.h"
#include "proto/curve_certificate.h"
#include "proto/value.h"

namespace tcrl::clients {

// The server answered ok: false.
class ServerError : public std::runtime_error {
 public:
  ServerError(std::string code, const std::string& message)
      : std::runtime_error(code + ": " + message), code_(std::move(code)) {}
  const std::string& code() const { return code_; }

 private:
  std::string code_;
};

// No reply after every retry.
class ServerUnavailable : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The server refused the connection's handshake: a key or security mismatch, which
// retrying cannot mend.
class ConnectionRefused : public std::runtime_error {
  using std::runtime_error::runtime_error;
};

class LazyPirateClient {
 public:
  // curve: the server's public key and this client's pair; none for a plaintext server.
  LazyPirateClient(std::string endpoint, int timeout_ms, int retries,
                   std::optional<proto::CurveClientKeys> curve = std::nullopt);

  // How long call() keeps asking again while the server answers unavailable with a hint.
  static constexpr std::chrono::seconds kMaxUnavailableWait{60};

  // Sends request (a map; v and id are added) and returns the reply map. Throws
  // ServerError on an error reply, ServerUnavailable when no reply came in time,
  // ConnectionRefused when the server refused the handshake.
  proto::Value call(proto::Map request);

  std::int64_t retries_used() const { return retries_used_; }

 private:
  void connect();
  // One request's bytes out, its reply (ok or not) back, with the timeouts and retries.
  proto::Value exchange(const std::string& bytes, std::int64_t id);

  std::string endpoint_;
  int timeout_ms_;
  int retries_;
  std::optional<proto::CurveClientKeys> curve_;
  zmq::context_t context_{1};
  std::unique_ptr<zmq::socket_t> socket_;
  std::unique_ptr<HandshakeMonitor> monitor_;  // of socket_
  std::int64_t next_id_ = 1;
  std::int64_t retries_used_ = 0;
};

}  // namespace tcrl::clients
