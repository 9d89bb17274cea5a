// Watches a client socket's connection handshakes (a ZeroMQ socket monitor) so that a
// refused one is reported at once instead of waiting out every retry: a CURVE server
// that does not know this client's key, a CURVE server met without keys, a plaintext
// server met with them, or a server whose key is not the one given.
#pragma once

#include <optional>
#include <string>

#include <zmq.hpp>

namespace tcrl::clients {

class HandshakeMonitor {
 public:
  // Starts watching socket, which must outlive this monitor; context is the socket's.
  HandshakeMonitor(zmq::context_t& context, zmq::socket_t& socket);

  // For zmq::poll next to the socket: readable when an event waits.
  void* handle() { return events_.handle(); }

  // Reads the events waiting; an explanation for the user once the server has refused
  // a handshake (its ZAP handler, or a mechanism mismatch), or closed the connection in
  // kClosedHandshakesToGiveUp handshakes in a row (what a CURVE server does to a
  // plaintext client or to a client that has the wrong server key).
  std::optional<std::string> refusal();

  static constexpr int kClosedHandshakesToGiveUp = 3;

 private:
  static constexpr const char* kMismatchAdvice =
      "with a CURVE server give --server-key (the server's NAME.key) and --client-key; with a plaintext server "
      "leave them out";

  zmq::socket_t events_;
  int closed_in_handshake_ = 0;  // since the last handshake that succeeded
};

}  // namespace tcrl::clients
