#include "service/access.h"

#include <spdlog/spdlog.h>

#include "proto/error.h"

namespace tcrl::service {
namespace {

class OpenAccess final : public Access {
 public:
  bool curve() const override { return false; }
  void check_client(const std::string&, bool) const override {}
  bool may_reach(const std::string&, const std::string&) const override { return true; }
  std::string name_of(const std::string&) const override { return {}; }
  bool admin(const std::string&) const override { return false; }
};

class KeyAccess final : public Access {
 public:
  explicit KeyAccess(const ClientKeys& keys) : keys_(keys) {}
  bool curve() const override { return true; }
  void check_client(const std::string& client, bool chose_routing_id) const override {
    if (!keys_.authorized(client)) {
      spdlog::warn("refused a request from key {}: it is no longer in --authorized-keys", client);
      throw proto::ProtocolError(proto::code::kUnauthorized,
                                 "this client's key is no longer in the server's --authorized-keys (it was removed at "
                                 "a reload): its connection may make no more requests");
    }
    if (chose_routing_id) {
      spdlog::debug("refused a request from {}: its connection set its own routing id", keys_.name_of(client));
      throw proto::ProtocolError(proto::code::kUnauthorized,
                                 "a CURVE server does not serve connections that set their own routing id "
                                 "(ZMQ_ROUTING_ID): a reply that comes later could reach another key that connects "
                                 "with the same id. Leave ZMQ_ROUTING_ID unset");
    }
  }
  bool may_reach(const std::string& client, const std::string& owner) const override {
    return client == owner || keys_.admin(client);
  }
  std::string name_of(const std::string& key) const override { return keys_.name_of(key); }
  bool admin(const std::string& client) const override { return keys_.admin(client); }

 private:
  const ClientKeys& keys_;
};

}  // namespace

void Access::check_owner(const std::string& client, const std::string& op, const std::string& session_id,
                         const std::string& owner) const {
  if (may_reach(client, owner)) return;
  spdlog::warn("client {} was refused {} on session {}, which belongs to {}", name_of(client), op, session_id,
               owner.empty() ? "no key (admins only)" : name_of(owner));
  throw proto::ProtocolError(proto::code::kUnauthorized,
                             "session " + session_id +
                                 (owner.empty() ? " was created without CURVE: only an admin key (STATE_DIR/admin-keys) may reach it"
                                                : " belongs to another client key"));
}

std::unique_ptr<Access> open_access() { return std::make_unique<OpenAccess>(); }

std::unique_ptr<Access> key_access(const ClientKeys& keys) { return std::make_unique<KeyAccess>(keys); }

}  // namespace tcrl::service
