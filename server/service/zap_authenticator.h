// The ZAP handler (ZeroMQ RFC 27) of a CURVE server's context, on its own thread: each
// CURVE handshake is admitted when the client's public key is one of ClientKeys', and
// refused otherwise, so an unknown key never reaches the request handler and gets no
// reply. An admitted client's messages carry its Z85 public key as their User-Id.
#pragma once

#include <atomic>
#include <set>
#include <string>
#include <thread>

#include <zmq.hpp>

#include "service/client_keys.h"

namespace tcrl::service {

class ZapAuthenticator {
 public:
  // Binds inproc://zeromq.zap.01 in context before returning, so that every socket made
  // afterwards is authenticated. Throws zmq::error_t when another handler holds it.
  ZapAuthenticator(zmq::context_t& context, const ClientKeys& keys);
  ~ZapAuthenticator();
  ZapAuthenticator(const ZapAuthenticator&) = delete;
  ZapAuthenticator& operator=(const ZapAuthenticator&) = delete;

 private:
  void run();
  void answer(std::vector<zmq::message_t>& request);

  const ClientKeys& keys_;
  zmq::socket_t socket_;
  std::atomic<bool> stop_{false};
  std::set<std::string> warned_;  // keys whose refusal was logged at warn (bounded)
  std::thread thread_;
};

}  // namespace tcrl::service
