// The live sessions by id, with the max-sessions limit. Thread-safe: the network thread
// creates, finds and closes; the learner takes snapshots.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "nn/rng.h"
#include "service/session.h"

namespace tcrl::service {

class SessionRegistry {
 public:
  // room_listener is given to every session (Session::set_room_listener).
  explicit SessionRegistry(std::size_t max_sessions, std::function<void()> room_listener = {});

  // Builds the session under a new id. Throws proto::ProtocolError (limit) when full,
  // agents::ConfigError on a bad spec.
  std::shared_ptr<Session> create(std::string name, agents::AgentSpec spec);
  // Adds a session restored from a checkpoint under its own id. Throws
  // proto::ProtocolError (limit) when full or the id is taken.
  void adopt(std::shared_ptr<Session> session);
  // Throws proto::ProtocolError (unknown_session).
  std::shared_ptr<Session> find(const std::string& id) const;
  // Null when there is no such session.
  std::shared_ptr<Session> find_if_open(const std::string& id) const;
  // Throws proto::ProtocolError (unknown_session).
  void close(const std::string& id);
  std::vector<std::shared_ptr<Session>> snapshot() const;
  std::size_t max_sessions() const { return max_sessions_; }

 private:
  std::size_t max_sessions_;
  std::function<void()> room_listener_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  nn::Rng id_rng_;
};

}  // namespace tcrl::service
