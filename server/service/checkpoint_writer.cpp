#include "service/checkpoint_writer.h"

#include <spdlog/spdlog.h>

#include "proto/error.h"
#include "service/checkpoint.h"
#include "service/reply.h"

namespace tcrl::service {

CheckpointWriter::CheckpointWriter(std::filesystem::path state_dir, Mailbox& mailbox,
                                   std::function<void()> after_snapshot)
    : state_dir_(std::move(state_dir)),
      mailbox_(mailbox),
      after_snapshot_(std::move(after_snapshot)),
      thread_([this] { run(); }) {}

CheckpointWriter::~CheckpointWriter() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void CheckpointWriter::save(std::shared_ptr<Session> session, std::string peer, proto::Value id) {
  std::string session_id = session->info().id;
  enqueue({Kind::save, std::move(session), std::move(session_id), std::move(peer), std::move(id)});
}

void CheckpointWriter::close(std::shared_ptr<Session> session, bool discard, std::string peer, proto::Value id) {
  std::string session_id = session->info().id;
  enqueue({discard ? Kind::discard : Kind::keep_closed, std::move(session), std::move(session_id), std::move(peer),
           std::move(id)});
}

void CheckpointWriter::enqueue(Job job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void CheckpointWriter::run() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stop_, and every job done
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    mailbox_.post(job.peer, perform(job));
  }
}

std::string CheckpointWriter::perform(const Job& job) {
  try {
    if (job.kind == Kind::discard) {
      remove_checkpoint(state_dir_, job.session_id);
      std::filesystem::remove(closed_dir(state_dir_) / (job.session_id + ".ckpt"));
      return ok_reply(job.id, {{"session", job.session_id}});
    }
    const SessionSnapshot snapshot = job.session->snapshot();
    if (after_snapshot_) after_snapshot_();
    if (job.kind == Kind::keep_closed) {
      const auto kept = retire_session(state_dir_, job.session_id, snapshot);
      spdlog::info("session {} closed; its checkpoint is kept as {}", job.session_id, kept.string());
      return ok_reply(job.id, {{"session", job.session_id}, {"kept", kept.string()}});
    }
    const auto file = write_checkpoint(state_dir_, job.session_id, snapshot);
    spdlog::debug("session {} saved to {} at {} env steps", job.session_id, file.string(), snapshot.env_steps);
    return ok_reply(job.id, {{"session", job.session_id}, {"path", file.string()}, {"env_steps", snapshot.env_steps}});
  } catch (const std::exception& e) {
    spdlog::error("session {}: checkpoint failed: {}", job.session_id, e.what());
    return error_reply(job.id, proto::code::kInternal, "session " + job.session_id + ": checkpoint failed: " + e.what());
  }
}

}  // namespace tcrl::service
