// The client keys a CURVE server admits: the public certificates in --authorized-keys
// (DIR/NAME.key, each key known by its NAME), and which of them are admins, listed in
// STATE_DIR/admin-keys (one NAME or Z85 public key per line, # for comments). Admins see
// and may act on every session; every other key only on the sessions it created.
// Thread-safe: the ZAP thread asks, the network thread asks and reloads (at SIGHUP).
#pragma once

#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>

namespace tcrl::service {

class ClientKeys {
 public:
  // Reads both now. Throws proto::CertificateError when the directory cannot be read;
  // unreadable certificates and admin entries are logged and left out.
  ClientKeys(std::filesystem::path authorized_dir, std::filesystem::path admin_file);

  // Reads both again; the old set stays when the directory cannot be read. Logs what changed.
  void reload();

  bool authorized(const std::string& key) const;
  bool admin(const std::string& key) const;
  // The certificate's NAME, or the key itself when it is not (or no longer) authorized.
  std::string name_of(const std::string& key) const;
  std::size_t size() const;

 private:
  // Throws proto::CertificateError when the directory cannot be read.
  void load();

  const std::filesystem::path authorized_dir_;
  const std::filesystem::path admin_file_;  // empty: no admins
  mutable std::mutex mutex_;
  std::map<std::string, std::string> names_;  // by public key
  std::set<std::string> admins_;
};

}  // namespace tcrl::service
