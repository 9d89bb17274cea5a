// The ZeroMQ side of tcrl-server: a ROUTER socket bound to the endpoint, frames checked,
// each request answered in arrival order by the RequestHandler.
#pragma once

#include <atomic>
#include <string>

#include <zmq.hpp>

#include "service/request_handler.h"

namespace tcrl::service {

class RouterLoop {
 public:
  // Binds now; throws zmq::error_t when the endpoint cannot be bound.
  RouterLoop(zmq::context_t& context, const ServerOptions& options, RequestHandler& handler);

  // The endpoint actually bound (a wildcard port resolved).
  std::string endpoint() const;

  // Serves until stop becomes true (checked at least every 100 ms); requests already
  // received are answered first.
  void run(const std::atomic<bool>& stop);

 private:
  void serve_one(std::vector<zmq::message_t>& frames);

  zmq::socket_t socket_;
  RequestHandler& handler_;
};

}  // namespace tcrl::service
