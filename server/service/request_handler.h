// Turns one request body into one reply body. Every failure, whatever it is, becomes an
// error reply with a code and a message; handle() never throws and a failed request
// leaves every session as it was.
#pragma once

#include <string>
#include <string_view>

#include "service/learner.h"
#include "service/server_options.h"
#include "service/session_registry.h"
#include "value.h"

namespace tcrl::service {

// A step request's fields, all read and checked before anything changes.
struct StepRequest {
  std::string actor;
  std::vector<float> obs;
  bool reset = false;
  bool explore = true;
  std::optional<std::int64_t> seq;
  std::optional<float> reward;  // required unless the step starts an episode
  bool terminated = false;
  bool truncated = false;
};

class RequestHandler {
 public:
  // learner is null with the sync learner.
  RequestHandler(const ServerOptions& options, SessionRegistry& registry, Learner* learner);

  std::string handle(std::string_view body);

  // The error reply for a failure found before a body could be read (stray frames).
  static std::string error_reply(const proto::Value& id, const std::string& code, const std::string& message);

 private:
  proto::Map dispatch(const std::string& op, const proto::Value& body);
  proto::Map hello();
  proto::Map create(const proto::Value& body);
  proto::Map act(const proto::Value& body);
  proto::Map step(const proto::Value& body);
  proto::Map advance_stream(Session& session, ActorStream& stream, StepRequest request);
  proto::Map observe(const proto::Value& body);
  proto::Map stats(const proto::Value& body);
  proto::Map list();
  proto::Map close(const proto::Value& body);
  proto::Map save(const proto::Value& body);
  void learn(Session& session, PendingTransition transition);

  const ServerOptions& options_;
  SessionRegistry& registry_;
  Learner* learner_;
};

}  // namespace tcrl::service
