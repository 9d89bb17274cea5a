// A whole tcrl-server, its parts built in the order they depend on each other: the
// session registry, the learner, the checkpoint writer, the request handler, the ROUTER
// loop, and the restorer, which reads the state dir's sessions while the server answers. tcrl-server's main and the integration tests both run this.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <string>

#include <zmq.hpp>

#include "service/checkpoint_writer.h"
#include "service/learner.h"
#include "service/mailbox.h"
#include "service/request_handler.h"
#include "service/restorer.h"
#include "service/router_loop.h"
#include "service/server_options.h"
#include "service/session_registry.h"

namespace tcrl::service {

class Server {
 public:
  // Binds and starts restoring the state dir's sessions. Throws zmq::error_t when the
  // endpoint cannot be bound, std::runtime_error when the state dir cannot be made.
  explicit Server(ServerOptions options);

  std::string endpoint() const { return loop_.endpoint(); }
  // The sessions the state dir held at start; restored() waits until each was read and
  // says how many came back.
  std::size_t to_restore() const;
  std::size_t restored();

  // Serves until stop is set. Then the learner stops at its next gradient step, queued
  // checkpoint jobs finish, and every session is checkpointed (with a state dir). False
  // when a session could not be saved.
  bool run(const std::atomic<bool>& stop);

 private:
  ServerOptions options_;
  zmq::context_t context_{1};
  Mailbox mailbox_;
  SessionRegistry registry_;
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<CheckpointWriter> writer_;
  RequestHandler handler_;
  RouterLoop loop_;
  std::unique_ptr<Restorer> restorer_;
};

}  // namespace tcrl::service
