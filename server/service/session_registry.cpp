#include "service/session_registry.h"

#include <cstdio>
#include <random>

#include "proto/error.h"
#include "proto/utf8.h"

namespace tcrl::service {

namespace {

double mib(std::size_t bytes) { return static_cast<double>(bytes) / (1 << 20); }

std::string mib_text(std::size_t bytes) { return std::to_string(static_cast<long long>(mib(bytes) + 0.5)); }

}  // namespace

SessionRegistry::SessionRegistry(const ServerOptions& options, std::function<void()> room_listener)
    : max_sessions_(options.max_sessions),
      max_session_mb_(options.max_session_mb),
      max_total_mb_(options.max_total_mb),
      learn_mode_(options.sync_learner ? LearnMode::sync : LearnMode::async),
      room_listener_(std::move(room_listener)) {}

void SessionRegistry::check_count_locked() const {
  if (sessions_.size() + closing_.size() + restoring_.size() >= max_sessions_) {
    throw proto::ProtocolError(proto::code::kLimit, "the server already holds " + std::to_string(sessions_.size()) +
                                                        " sessions, its --max-sessions limit");
  }
}

void SessionRegistry::check_memory(const Session* session, std::size_t session_extra, std::size_t server_extra,
                                   const std::string& what) const {
  const std::size_t session_bytes = (session ? session->memory_bytes() : 0) + session_extra;
  if (mib(session_bytes) > static_cast<double>(max_session_mb_)) {
    throw proto::ProtocolError(proto::code::kLimit,
                               what + " would bring " + (session ? "this session" : "it") + " to about " +
                                   mib_text(session_bytes) + " MiB, the limit is " + std::to_string(max_session_mb_) +
                                   " MiB (--max-session-mb)");
  }
  std::size_t total = server_extra;
  {
    std::lock_guard lock(mutex_);
    for (const auto* sessions : {&sessions_, &closing_}) {
      for (const auto& [id, s] : *sessions) total += s->memory_bytes();
    }
  }
  if (mib(total) > static_cast<double>(max_total_mb_)) {
    throw proto::ProtocolError(proto::code::kLimit, what + " would bring the server's sessions to about " +
                                                        mib_text(total) + " MiB, the limit is " +
                                                        std::to_string(max_total_mb_) + " MiB (--max-total-mb)");
  }
}

std::shared_ptr<Session> SessionRegistry::create(std::string name, agents::AgentSpec spec, std::size_t waiting_bytes,
                                                 std::string owner) {
  {
    std::lock_guard lock(mutex_);
    check_count_locked();
  }
  const std::size_t bytes = agents::estimated_memory_bytes(spec);
  check_memory(nullptr, bytes, waiting_bytes + bytes, "this session (nets and replay buffer)");
  std::string id;
  {
    std::lock_guard lock(mutex_);
    do {
      char text[17];
      const std::uint64_t draw = (static_cast<std::uint64_t>(id_source_()) << 32) | id_source_();
      std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(draw));
      id = text;
    } while (sessions_.count(id) > 0 || restoring_.count(id) > 0);
  }
  auto session = std::make_shared<Session>(SessionInfo{id, std::move(name), std::move(spec), std::move(owner)},
                                           learn_mode_);
  session->set_room_listener(room_listener_);
  std::lock_guard lock(mutex_);
  check_count_locked();
  sessions_[id] = session;
  return session;
}

void SessionRegistry::adopt(std::shared_ptr<Session> session) {
  if (session->learn_mode() != learn_mode_) throw std::logic_error("a session built for another learner mode");
  check_memory(nullptr, session->memory_bytes(), session->memory_bytes(), "this session (nets and replay buffer)");
  session->set_room_listener(room_listener_);
  std::lock_guard lock(mutex_);
  restoring_.erase(session->info().id);  // it no longer waits to be counted
  check_count_locked();
  if (!sessions_.emplace(session->info().id, session).second) {
    throw proto::ProtocolError(proto::code::kLimit, "session id " + session->info().id + " is already taken");
  }
}

std::shared_ptr<Session> SessionRegistry::find(const std::string& id) const {
  auto session = find_if_open(id);
  if (session) return session;
  {
    std::lock_guard lock(mutex_);
    if (restoring_.count(id) > 0) {
      throw proto::ProtocolError(proto::code::kUnavailable,
                                 "session " + id + " is still being restored from its checkpoint; retry shortly", 500);
    }
  }
  throw proto::ProtocolError(proto::code::kUnknownSession, "no session \"" + proto::clip(id, 64) + "\"");
}

void SessionRegistry::expect_restore(const std::map<std::string, std::string>& owners) {
  std::lock_guard lock(mutex_);
  restoring_.insert(owners.begin(), owners.end());
}

std::optional<std::string> SessionRegistry::restoring_owner(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto found = restoring_.find(id);
  if (found == restoring_.end()) return std::nullopt;
  return found->second;
}

void SessionRegistry::restore_done(const std::string& id) {
  std::lock_guard lock(mutex_);
  restoring_.erase(id);
}

std::map<std::string, std::string> SessionRegistry::restoring() const {
  std::lock_guard lock(mutex_);
  return restoring_;
}

std::shared_ptr<Session> SessionRegistry::find_if_open(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(id);
  return it == sessions_.end() ? nullptr : it->second;
}

void SessionRegistry::close(const std::string& id) {
  begin_close(id);
  finish_close(id);
}

void SessionRegistry::begin_close(const std::string& id) {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(id);
  if (it == sessions_.end()) {
    throw proto::ProtocolError(proto::code::kUnknownSession, "no session \"" + proto::clip(id, 64) + "\"");
  }
  closing_[id] = std::move(it->second);
  sessions_.erase(it);
}

void SessionRegistry::finish_close(const std::string& id) {
  std::lock_guard lock(mutex_);
  closing_.erase(id);
}

void SessionRegistry::abort_close(const std::string& id) {
  std::lock_guard lock(mutex_);
  const auto it = closing_.find(id);
  if (it == closing_.end()) return;
  sessions_[id] = std::move(it->second);
  closing_.erase(it);
}

bool SessionRegistry::closing(const std::string& id) const {
  std::lock_guard lock(mutex_);
  return closing_.count(id) > 0;
}

std::vector<std::shared_ptr<Session>> SessionRegistry::snapshot() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Session>> out;
  for (const auto& [id, s] : sessions_) out.push_back(s);
  return out;
}

}  // namespace tcrl::service
