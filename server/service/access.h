// Who may reach what. Without CURVE every client reaches every session (open_access).
// With CURVE (key_access) a request counts only while its key is in the current
// --authorized-keys set, so a key removed at SIGHUP loses its open connection too; a key
// reaches the sessions it created, and an admin (STATE_DIR/admin-keys) every session.
#pragma once

#include <memory>
#include <string>

#include "service/client_keys.h"

namespace tcrl::service {

class Access {
 public:
  virtual ~Access() = default;
  // Whether clients are CURVE keys.
  virtual bool curve() const = 0;
  // Throws proto::ProtocolError (unauthorized) when client's key is no longer authorized,
  // or, with CURVE, when its connection chose its own routing id: replies that come later
  // (a save, a configure, a parked step) are routed by that id, and once the connection
  // closes another key could connect with the same id and receive them. Ids the server
  // assigns are never reused and cannot be guessed from outside.
  virtual void check_client(const std::string& client, bool chose_routing_id) const = 0;
  // Whether client may see and act on a session that owner created.
  virtual bool may_reach(const std::string& client, const std::string& owner) const = 0;
  // Throws unauthorized (and logs who was refused) unless client may reach session_id.
  void check_owner(const std::string& client, const std::string& op, const std::string& session_id,
                   const std::string& owner) const;
  // A key's certificate NAME for logs and replies; empty without CURVE.
  virtual std::string name_of(const std::string& key) const = 0;
  virtual bool admin(const std::string& client) const = 0;
};

// Every client reaches every session.
std::unique_ptr<Access> open_access();
// keys decide; they must outlive the Access (they are reloaded in place at SIGHUP).
std::unique_ptr<Access> key_access(const ClientKeys& keys);

}  // namespace tcrl::service
