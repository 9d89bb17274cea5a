// What makes a retried create safe: a client names each create with a token (create's
// `token` field), and a create whose token the server has seen from the same key answers
// the session that token made instead of making another. Without it, a create whose reply
// was late (a busy server) and which the client sent again left an unused session behind,
// and under load such leftovers could fill --max-sessions. The last kMaxTokens tokens are
// kept, in memory only (a restart forgets them). Network thread only.
#pragma once

#include <cstddef>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>

namespace tcrl::service {

class CreateTokens {
 public:
  static constexpr std::size_t kMaxTokens = 4096;

  // The session the token made for owner (a CURVE key; empty without CURVE), if it is kept.
  std::optional<std::string> session_of(const std::string& owner, const std::string& token) const;
  void remember(const std::string& owner, const std::string& token, const std::string& session);

 private:
  using Key = std::pair<std::string, std::string>;  // owner, token
  std::map<Key, std::string> sessions_;
  std::deque<Key> order_;  // oldest first
};

}  // namespace tcrl::service
