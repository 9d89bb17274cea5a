// The checkpoint writer: a thread that snapshots sessions and writes (or removes) their
// checkpoints in the order asked, so the network thread never waits for a learner's step
// or for the disk. Each job's reply is posted to the mailbox once its file is on disk (or
// gone): a client whose save succeeded knows its session would survive a crash. Every
// --checkpoint-every seconds it also checkpoints each session that learned anything since
// its last good checkpoint, so a crash loses at most that much; a write that fails (a full
// or read-only disk) leaves the previous checkpoints as they were and is tried again at
// the next period.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "proto/value.h"
#include "service/mailbox.h"
#include "service/session.h"
#include "service/session_registry.h"

namespace tcrl::service {

class CheckpointWriter {
 public:
  // after_snapshot runs after each snapshot or change (the learner skipped that session
  // meanwhile).
  // checkpoint_every_seconds 0: no periodic checkpoints.
  CheckpointWriter(std::filesystem::path state_dir, SessionRegistry& registry, Mailbox& mailbox,
                   std::function<void()> after_snapshot, double checkpoint_every_seconds);
  ~CheckpointWriter();  // finishes the jobs queued, then joins
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  // The save op: replies {session, path, env_steps} to `to`, or `unavailable` naming what
  // failed (the previous checkpoints are intact).
  void save(std::shared_ptr<Session> session, ReplyAddress to, proto::Value id);
  // The close op's disk part, for a session the registry is closing (begin_close): its
  // final state is kept in closed_dir() (checkpoint.h) and its live checkpoints removed,
  // then the registry forgets it and the reply is {session, kept: path}; with discard all
  // are deleted and the reply is {session}. When that fails, the registry gets the session
  // back as it was and the reply is `unavailable`.
  void close(std::shared_ptr<Session> session, bool discard, ReplyAddress to, proto::Value id);
  // A change that reaches the session's checkpoint before its client hears of it (the
  // configure op): runs change on this thread (so the network thread never waits for the
  // learner), saves the session, and replies change's fields plus `saved` (the path) or,
  // when the write failed, `save_error` (the change stays made). A ConfigError from change
  // is replied bad_field, and nothing is saved.
  void change_and_save(std::shared_ptr<Session> session, std::function<proto::Map()> change, ReplyAddress to,
                       proto::Value id);

 private:
  enum class Kind { save, keep_closed, discard, change_and_save };
  struct Job {
    Kind kind;
    std::shared_ptr<Session> session;
    std::string session_id;
    ReplyAddress to;
    proto::Value id;
    std::function<proto::Map()> change;  // change_and_save
  };
  std::string change_and_save(const Job& job);
  void enqueue(Job job);
  void run();
  std::string perform(const Job& job);
  void checkpoint_changed_sessions();

  std::filesystem::path state_dir_;
  SessionRegistry& registry_;
  Mailbox& mailbox_;
  std::function<void()> after_snapshot_;
  std::chrono::steady_clock::duration period_;  // zero: none
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace tcrl::service
