// What an op may touch, and nothing more: the server's options and limits, the sessions,
// the learner, what checkpoints do, who may reach what, and the requests that wait for a
// learner. Each op is a free function of (OpContext&, Request&) that returns its reply's
// fields, or none when the reply comes later through the mailbox; it throws
// proto::ProtocolError for anything the client must fix.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "proto/value.h"
#include "service/access.h"
#include "service/create_tokens.h"
#include "service/durability.h"
#include "service/learner.h"
#include "service/parked_requests.h"
#include "service/request.h"
#include "service/server_options.h"
#include "service/session_registry.h"

namespace tcrl::service::ops {

struct OpContext {
  const ServerOptions& options;
  SessionRegistry& registry;
  Learner* learner;          // null with the sync learner
  Durability& durability;
  const Access& access;
  ParkedRequests& parked;
  std::vector<std::string> op_names;  // every op, in the order hello lists them
  CreateTokens create_tokens;         // create's tokens: a retried create answers its first's session

  // Tells the async learner that a session has transitions; nothing with the sync one.
  void wake_learner() const {
    if (learner != nullptr) learner->notify();
  }
  // Throws limit when extra_bytes more for session would pass the memory limits
  // (SessionRegistry::check_memory); requests already waiting count towards the total.
  void check_memory(const Session* session, std::size_t extra_bytes, const std::string& what) const {
    registry.check_memory(session, extra_bytes, parked.bytes() + extra_bytes, what);
  }
};

using OpResult = std::optional<proto::Map>;

}  // namespace tcrl::service::ops
