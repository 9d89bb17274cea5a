// Turns request bodies into reply bodies: reads the envelope, routes the op to its row in
// the route table (service/ops/), and maps whatever the op throws to an error reply with a
// code and a message; a failed request leaves every session as it was. Every row gets the
// same checks first (the client's key is still authorized; the session exists and the
// client may reach it) and the same logging and metrics after.
//
// Nothing here waits: steps and observes that find their learner's queue full wait in
// ParkedRequests, and save, close and configure hand their work to the checkpoint writer
// when there is one (Durability).
// Deferred replies go out through the mailbox.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "service/access.h"
#include "service/checkpoint_writer.h"
#include "service/client_keys.h"
#include "service/durability.h"
#include "service/learner.h"
#include "service/mailbox.h"
#include "service/metrics.h"
#include "service/ops/op_context.h"
#include "service/parked_requests.h"
#include "service/request_decoder.h"
#include "service/server_options.h"
#include "service/session_registry.h"

namespace tcrl::service {

class RequestHandler {
 public:
  // learner is null with the sync learner, writer null without a state dir, keys null
  // without CURVE (then every client may reach every session), metrics null without
  // --metrics-endpoint.
  RequestHandler(const ServerOptions& options, SessionRegistry& registry, Learner* learner,
                 CheckpointWriter* writer, Mailbox& mailbox, const ClientKeys* keys = nullptr,
                 Metrics* metrics = nullptr);

  // The reply, or none when it will come through the mailbox. client is the sender's
  // CURVE key (its messages' User-Id), empty without CURVE; chose_routing_id tells that
  // the connection set its own routing id (peer); a reply that comes later goes only to
  // connection, the socket the request came on.
  // decoded: the body decoded already (service/request_decoder.h), or why it could not be.
  std::optional<std::string> handle(std::string peer, std::string_view body, std::string client = {},
                                    bool chose_routing_id = false, Connection connection = {},
                                    DecodedRequest* decoded = nullptr);
  // The reply to a request refused before it was handled (a connection with too many
  // requests waiting): a `limit` error with message and the request's id when it has one.
  std::string refuse(std::string_view body, const std::string& message, std::int64_t retry_after_ms);
  // Network thread, after a wake-up: answers the parked requests that now fit.
  void resume() { parked_.resume(); }
  // At shutdown: every parked request is answered `unavailable`.
  void abandon_parked() { parked_.abandon(); }

 private:
  // A row of the route table: the op's name on the wire, its function, and whether it
  // works on a session (then the session is found and the owner checked first).
  struct Route {
    const char* name;
    ops::OpResult (*run)(ops::OpContext&, Request&);
    bool needs_session;
  };
  // Every op, in the order hello lists them.
  static const std::vector<Route>& routes();
  // The row for op, or null when there is none.
  static const Route* find_route(const std::string& op);
  // The row for op; throws unknown_op naming the ops there are.
  static const Route& route(const std::string& op);

  // How a request was answered: "ok", or an error's code and message.
  struct Outcome {
    std::string code = "ok";
    std::string message;
  };
  // The reply to run's outcome, which outcome (when given) records.
  std::optional<std::string> answer(const proto::Value& id, const std::function<ops::OpResult()>& run,
                                    Outcome* outcome = nullptr);
  // The checks every row gets, then the row's op.
  ops::OpResult run(const Route& route, Request& request);
  // A parked request run again (ParkedRequests' rerun).
  std::optional<std::string> rerun(ParkedRequest& parked, const std::shared_ptr<Session>& session);

  const ServerOptions& options_;
  SessionRegistry& registry_;
  Metrics* metrics_;
  std::unique_ptr<Access> access_;
  ParkedRequests parked_;
  std::unique_ptr<Durability> durability_;
  ops::OpContext context_;
};

}  // namespace tcrl::service
