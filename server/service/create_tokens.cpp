#include "service/create_tokens.h"

namespace tcrl::service {

std::optional<std::string> CreateTokens::session_of(const std::string& owner, const std::string& token) const {
  const auto it = sessions_.find({owner, token});
  if (it == sessions_.end()) return std::nullopt;
  return it->second;
}

void CreateTokens::remember(const std::string& owner, const std::string& token, const std::string& session) {
  Key key{owner, token};
  if (!sessions_.emplace(key, session).second) return;
  order_.push_back(std::move(key));
  if (order_.size() > kMaxTokens) {
    sessions_.erase(order_.front());
    order_.pop_front();
  }
}

}  // namespace tcrl::service
