// A whole tcrl-server, its parts built in the order they depend on each other: the
// session registry, the learner, the checkpoint writer, the request handler, the ROUTER
// loop, and the restorer, which reads the state dir's sessions while the server answers.
// With CURVE, the client keys and their ZAP handler come first, before anything binds.
// tcrl-server's main and the integration tests both run this.
#pragma once

#include <atomic>
#include <cstddef>
#include <future>
#include <memory>
#include <string>

#include <zmq.hpp>

#include "proto/curve_certificate.h"
#include "service/checkpoint_writer.h"
#include "service/client_keys.h"
#include "service/connection_identity.h"
#include "service/learner.h"
#include "service/mailbox.h"
#include "service/metrics.h"
#include "service/request_handler.h"
#include "service/restorer.h"
#include "service/router_loop.h"
#include "service/server_options.h"
#include "service/session_registry.h"
#include "service/zap_authenticator.h"

namespace tcrl::service {

class Server {
 public:
  // Binds and starts restoring the state dir's sessions. Throws zmq::error_t when the
  // endpoint cannot be bound, std::runtime_error when the state dir cannot be made or a
  // CURVE certificate or the authorized keys directory cannot be read.
  explicit Server(ServerOptions options);

  std::string endpoint() const { return loop_.endpoint(); }
  // Replies not sent (RouterLoop::dropped_replies) and requests answered with nothing
  // (RouterLoop::unanswered_reserved_ids) so far. Any thread.
  std::size_t dropped_replies() const { return loop_.dropped_replies(); }
  std::size_t unanswered_reserved_ids() const { return loop_.unanswered_reserved_ids(); }
  // The server's CURVE public key (Z85), empty without CURVE.
  const std::string& public_key() const { return certificate_.public_key; }
  // Null without CURVE.
  ClientKeys* client_keys() { return keys_.get(); }
  // Where /metrics is served (http://HOST:PORT/metrics), empty without --metrics-endpoint.
  std::string metrics_url() const { return metrics_ ? metrics_->url() : std::string(); }
  // The sessions the state dir held at start; restored() waits until each was read and
  // says how many came back.
  std::size_t to_restore() const;
  std::size_t restored();

  // Serves until stop is set. Then the learner stops at its next gradient step, queued
  // checkpoint jobs finish, and every session is checkpointed (with a state dir). False
  // when a session could not be saved. When reload_keys is set (at SIGHUP), the client
  // keys are read again on a thread of their own and it is cleared.
  bool run(const std::atomic<bool>& stop, std::atomic<bool>* reload_keys = nullptr);

 private:
  // First: libzmq draws its sockets' first routing ids from rand(), seeded here before any
  // socket exists (service/connection_identity.h).
  RoutingIdSeed routing_id_seed_;
  // Sync: the offline gradient steps sessions owe (train_offline), a slice of about
  // kOfflineSlice (at least one step) between requests; true while any are owed.
  bool pay_offline_steps(const std::atomic<bool>& stop);
  static constexpr std::chrono::milliseconds kOfflineSlice{5};

  ServerOptions options_;
  proto::CurveCertificate certificate_;  // the server's own, with CURVE
  zmq::context_t context_{1};
  std::unique_ptr<ClientKeys> keys_;
  std::unique_ptr<ZapAuthenticator> zap_;
  Mailbox mailbox_;
  SessionRegistry registry_;
  std::unique_ptr<Metrics> metrics_;
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<CheckpointWriter> writer_;
  RequestHandler handler_;
  RouterLoop loop_;
  std::unique_ptr<Restorer> restorer_;
  std::future<void> reloading_;  // the client keys being read again after a SIGHUP
};

}  // namespace tcrl::service
