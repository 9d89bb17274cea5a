#include "service/session_registry.h"

#include <cstdio>
#include <random>

#include "proto/error.h"
#include "proto/utf8.h"

namespace tcrl::service {

SessionRegistry::SessionRegistry(std::size_t max_sessions, std::function<void()> room_listener)
    : max_sessions_(max_sessions), room_listener_(std::move(room_listener)), id_rng_(std::random_device{}()) {}

std::shared_ptr<Session> SessionRegistry::create(std::string name, agents::AgentSpec spec) {
  {
    std::lock_guard lock(mutex_);
    if (sessions_.size() >= max_sessions_) {
      throw proto::ProtocolError(proto::code::kLimit, "the server already holds " +
                                                          std::to_string(sessions_.size()) +
                                                          " sessions, its --max-sessions limit");
    }
  }
  std::string id;
  {
    std::lock_guard lock(mutex_);
    do {
      char text[17];
      std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(id_rng_()));
      id = text;
    } while (sessions_.count(id) > 0);
  }
  auto session = std::make_shared<Session>(SessionInfo{id, std::move(name), std::move(spec)});
  session->set_room_listener(room_listener_);
  std::lock_guard lock(mutex_);
  if (sessions_.size() >= max_sessions_) {
    throw proto::ProtocolError(proto::code::kLimit, "the server holds its --max-sessions limit of sessions");
  }
  sessions_[id] = session;
  return session;
}

void SessionRegistry::adopt(std::shared_ptr<Session> session) {
  session->set_room_listener(room_listener_);
  std::lock_guard lock(mutex_);
  if (sessions_.size() >= max_sessions_) {
    throw proto::ProtocolError(proto::code::kLimit, "the server holds its --max-sessions limit of sessions");
  }
  if (!sessions_.emplace(session->info().id, session).second) {
    throw proto::ProtocolError(proto::code::kLimit, "session id " + session->info().id + " is already taken");
  }
}

std::shared_ptr<Session> SessionRegistry::find(const std::string& id) const {
  auto session = find_if_open(id);
  if (!session) throw proto::ProtocolError(proto::code::kUnknownSession, "no session \"" + proto::clip(id, 64) + "\"");
  return session;
}

std::shared_ptr<Session> SessionRegistry::find_if_open(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : it->second;
}

void SessionRegistry::close(const std::string& id) {
  std::lock_guard lock(mutex_);
  if (sessions_.erase(id) == 0) {
    throw proto::ProtocolError(proto::code::kUnknownSession, "no session \"" + proto::clip(id, 64) + "\"");
  }
}

std::vector<std::shared_ptr<Session>> SessionRegistry::snapshot() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Session>> out;
  for (const auto& [id, s] : sessions_) out.push_back(s);
  return out;
}

}  // namespace tcrl::service
