// The live sessions by id, and what admits one: the --max-sessions limit and the memory
// limits (--max-session-mb, --max-total-mb). Thread-safe: the network thread creates,
// finds and closes; the learner takes snapshots.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "service/server_options.h"
#include "service/session.h"

namespace tcrl::service {

class SessionRegistry {
 public:
  // The limits come from options; room_listener is given to every session
  // (Session::set_room_listener).
  explicit SessionRegistry(const ServerOptions& options, std::function<void()> room_listener = {});

  // How its sessions learn: sync with --learner sync, else async.
  LearnMode learn_mode() const { return learn_mode_; }

  // Builds the session under a new id. Throws proto::ProtocolError (limit) when the server
  // holds --max-sessions or the session's estimated memory (agents::estimated_memory_bytes)
  // does not fit, with waiting_bytes held outside the sessions; agents::ConfigError on a
  // bad spec. owner is the creating client's CURVE key (empty without CURVE).
  std::shared_ptr<Session> create(std::string name, agents::AgentSpec spec, std::size_t waiting_bytes = 0,
                                  std::string owner = {});
  // Adds a session restored from a checkpoint (built for learn_mode()) under its own id. Throws
  // proto::ProtocolError (limit) when it is not admitted, as for create, or the id is taken.
  void adopt(std::shared_ptr<Session> session);
  // Throws proto::ProtocolError (limit) when session (null: a new one) growing by
  // session_extra bytes would pass --max-session-mb, or the sessions' memory plus
  // server_extra would pass --max-total-mb. what names the growth in the message.
  void check_memory(const Session* session, std::size_t session_extra, std::size_t server_extra,
                    const std::string& what) const;
  // Throws proto::ProtocolError: unknown_session, or unavailable with a retry hint while the
  // session is still being restored.
  std::shared_ptr<Session> find(const std::string& id) const;
  // Sessions whose checkpoints are being read at start: they count against --max-sessions
  // and find() asks to retry them until restore_done() (adopted or not). By id, with the
  // owner their checkpoints name (checkpoint.h: restoring_owner), for list.
  void expect_restore(const std::map<std::string, std::string>& owners);
  void restore_done(const std::string& id);
  std::map<std::string, std::string> restoring() const;
  // The owner of a session being restored; none when id is not being restored.
  std::optional<std::string> restoring_owner(const std::string& id) const;
  // Null when there is no such session.
  std::shared_ptr<Session> find_if_open(const std::string& id) const;
  // Throws proto::ProtocolError (unknown_session).
  void close(const std::string& id);
  // A close in two steps, for one whose checkpoint is written on another thread:
  // begin_close takes the session out of find() and snapshot() (throws unknown_session);
  // then finish_close forgets it, or abort_close, when the close failed, puts it back as it
  // was. closing() is true in between.
  void begin_close(const std::string& id);
  void finish_close(const std::string& id);
  void abort_close(const std::string& id);
  bool closing(const std::string& id) const;
  std::vector<std::shared_ptr<Session>> snapshot() const;

 private:
  // Throws limit when holding max_sessions_; mutex_ held.
  void check_count_locked() const;

  std::size_t max_sessions_;
  std::size_t max_session_mb_;
  std::size_t max_total_mb_;
  LearnMode learn_mode_;
  std::function<void()> room_listener_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Session>> sessions_;
  std::map<std::string, std::shared_ptr<Session>> closing_;  // still in memory, still counted
  std::map<std::string, std::string> restoring_;  // id -> owner
  std::random_device id_source_;  // the kernel's random numbers: one id tells nothing of the next
};

}  // namespace tcrl::service
