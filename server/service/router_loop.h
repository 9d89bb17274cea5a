// The ZeroMQ side of tcrl-server: a ROUTER socket bound to the endpoint, frames checked,
// each request handed to the RequestHandler in arrival order, and every reply sent, the
// ones that come later through the mailbox included. A peer that does not read its replies
// costs at most --max-unread-replies of them (ZMQ_SNDHWM); the rest are dropped and logged.
#pragma once

#include <atomic>
#include <set>
#include <string>

#include <zmq.hpp>

#include "service/mailbox.h"
#include "service/request_handler.h"

namespace tcrl::service {

class RouterLoop {
 public:
  // Binds now; throws zmq::error_t when the endpoint cannot be bound.
  RouterLoop(zmq::context_t& context, const ServerOptions& options, RequestHandler& handler, Mailbox& mailbox);

  // The endpoint actually bound (a wildcard port resolved).
  std::string endpoint() const;

  // Serves until stop becomes true (checked at least every 100 ms); requests already
  // received are answered first, parked ones answered `unavailable`.
  void run(const std::atomic<bool>& stop);

  // Replies dropped so far because their peer had --max-unread-replies unread, or was gone.
  std::size_t dropped_replies() const { return dropped_; }

 private:
  void serve_one(std::vector<zmq::message_t>& frames);
  void send(const std::string& peer, const std::string& body, bool delimited = true);
  void send_mailbox();

  zmq::socket_t socket_;
  RequestHandler& handler_;
  Mailbox& mailbox_;
  std::size_t dropped_ = 0;
  std::set<std::string> warned_peers_;  // each peer's first dropped reply is logged
};

}  // namespace tcrl::service
