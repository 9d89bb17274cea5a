// A request as the service holds it: who sent it (the connection, and with CURVE the
// client's key), the id to echo, the op, the decoded body and the bytes it came as.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "proto/value.h"
#include "service/connection_identity.h"
#include "service/session.h"

namespace tcrl::service {

struct Request {
  Request(std::string peer_, std::string client_, bool chose_routing_id_ = false, Connection connection_ = {})
      : peer(std::move(peer_)), client(std::move(client_)), chose_routing_id(chose_routing_id_),
        connection(connection_) {}

  // Who asked, the id and the op, without the body: what a deferred reply needs.
  Request envelope() const {
    Request kept(peer, client, chose_routing_id, connection);
    kept.id = id;
    kept.op = op;
    return kept;
  }
  // Where a deferred reply goes: only to the connection this request came on.
  ReplyAddress reply_address() const { return {peer, connection}; }

  std::string peer;
  std::string client;  // the Z85 public key CURVE authenticated; empty without CURVE
  bool chose_routing_id = false;  // the connection set its own ZMQ_ROUTING_ID (peer is that id)
  Connection connection;          // the socket it came on (none for inproc)
  proto::Value id;
  std::string op;
  proto::Value body;
  std::string_view raw;  // valid while the request is handled, not once it is parked
  std::shared_ptr<Session> session;  // the open session body.session names, for ops that need one
};

}  // namespace tcrl::service
