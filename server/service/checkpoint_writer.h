// The checkpoint writer: a thread that snapshots sessions and writes (or removes) their
// checkpoints in the order asked, so the network thread never waits for a learner's step
// or for the disk. Each job's reply is posted to the mailbox once its file is on disk (or
// gone): a client whose save succeeded knows its session would survive a crash.
#pragma once

#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "service/mailbox.h"
#include "service/session.h"

namespace tcrl::service {

class CheckpointWriter {
 public:
  // after_snapshot runs after each snapshot (the learner skipped that session meanwhile).
  CheckpointWriter(std::filesystem::path state_dir, Mailbox& mailbox, std::function<void()> after_snapshot);
  ~CheckpointWriter();  // finishes the jobs queued, then joins
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  // The save op: replies {session, path, env_steps} to peer, or an `internal` error naming
  // what failed.
  void save(std::shared_ptr<Session> session, std::string peer, proto::Value id);
  // The close op's disk part, for a session already out of the registry: its final state
  // is kept in closed_dir() (checkpoint.h) and its live checkpoint removed, then replies
  // {session, kept: path}; with discard both are deleted and the reply is {session}.
  void close(std::shared_ptr<Session> session, bool discard, std::string peer, proto::Value id);

 private:
  enum class Kind { save, keep_closed, discard };
  struct Job {
    Kind kind;
    std::shared_ptr<Session> session;
    std::string session_id;
    std::string peer;
    proto::Value id;
  };
  void enqueue(Job job);
  void run();
  std::string perform(const Job& job);

  std::filesystem::path state_dir_;
  Mailbox& mailbox_;
  std::function<void()> after_snapshot_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace tcrl::service
