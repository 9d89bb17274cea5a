#include "service/checkpoint_writer.h"

#include <spdlog/spdlog.h>

#include "proto/error.h"
#include "service/checkpoint.h"
#include "service/reply.h"

namespace tcrl::service {

CheckpointWriter::CheckpointWriter(std::filesystem::path state_dir, SessionRegistry& registry, Mailbox& mailbox,
                                   std::function<void()> after_snapshot, double checkpoint_every_seconds)
    : state_dir_(std::move(state_dir)),
      registry_(registry),
      mailbox_(mailbox),
      after_snapshot_(std::move(after_snapshot)),
      period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(checkpoint_every_seconds))),
      thread_([this] { run(); }) {}

CheckpointWriter::~CheckpointWriter() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void CheckpointWriter::save(std::shared_ptr<Session> session, ReplyAddress to, proto::Value id) {
  std::string session_id = session->info().id;
  enqueue({Kind::save, std::move(session), std::move(session_id), std::move(to), std::move(id), {}});
}

void CheckpointWriter::close(std::shared_ptr<Session> session, bool discard, ReplyAddress to, proto::Value id) {
  std::string session_id = session->info().id;
  enqueue({discard ? Kind::discard : Kind::keep_closed, std::move(session), std::move(session_id), std::move(to),
           std::move(id), {}});
}

void CheckpointWriter::change_and_save(std::shared_ptr<Session> session, std::function<proto::Map()> change,
                                       ReplyAddress to, proto::Value id) {
  std::string session_id = session->info().id;
  enqueue({Kind::change_and_save, std::move(session), std::move(session_id), std::move(to), std::move(id),
           std::move(change)});
}

void CheckpointWriter::enqueue(Job job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void CheckpointWriter::run() {
  const bool periodic = period_ > std::chrono::steady_clock::duration::zero();
  auto next_due = std::chrono::steady_clock::now() + period_;
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      const auto ready = [this] { return stop_ || !jobs_.empty(); };
      if (periodic) {
        wake_.wait_until(lock, next_due, ready);
      } else {
        wake_.wait(lock, ready);
      }
      if (jobs_.empty()) {
        if (stop_) return;  // every job done; the server checkpoints every session itself
        lock.unlock();
        checkpoint_changed_sessions();
        next_due = std::chrono::steady_clock::now() + period_;
        continue;
      }
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    mailbox_.post(job.to, perform(job));
  }
}

void CheckpointWriter::checkpoint_changed_sessions() {
  for (const auto& session : registry_.snapshot()) {
    if (!session->changed_since_checkpoint()) continue;
    try {
      const auto file = save_session(state_dir_, *session);
      spdlog::info("session {} checkpointed to {} at {} env steps", session->info().id, file.string(),
                   session->book().checkpoint_status().env_steps);
    } catch (const std::exception& e) {
      spdlog::error("session {}: periodic checkpoint failed, the previous one is kept; retrying in the next period: {}",
                    session->info().id, e.what());
    }
    if (after_snapshot_) after_snapshot_();
  }
}

std::string CheckpointWriter::change_and_save(const Job& job) {
  proto::Map fields;
  try {
    fields = job.change();
  } catch (const agents::ConfigError& e) {
    if (after_snapshot_) after_snapshot_();  // the change may have paused the learner
    return error_reply(job.id, proto::code::kBadField, e.what());
  } catch (const std::exception& e) {
    if (after_snapshot_) after_snapshot_();
    spdlog::error("session {}: internal error in a change: {}", job.session_id, e.what());
    return error_reply(job.id, proto::code::kInternal, e.what());
  }
  try {
    const auto file = save_session(state_dir_, *job.session);
    if (after_snapshot_) after_snapshot_();
    fields.emplace_back("saved", file.string());
  } catch (const std::exception& e) {
    if (after_snapshot_) after_snapshot_();
    spdlog::error("session {}: the checkpoint after a change failed, the change stays made: {}", job.session_id,
                  e.what());
    fields.emplace_back("save_error", e.what());
  }
  return ok_reply(job.id, std::move(fields));
}

std::string CheckpointWriter::perform(const Job& job) {
  if (job.kind == Kind::change_and_save) return change_and_save(job);
  try {
    if (job.kind == Kind::discard) {
      remove_checkpoint(state_dir_, job.session_id);
      remove_checkpoint(closed_dir(state_dir_), job.session_id);
      registry_.finish_close(job.session_id);
      return ok_reply(job.id, {{"session", job.session_id}});
    }
    if (job.kind == Kind::keep_closed) {
      const SessionSnapshot snapshot = job.session->snapshot();
      if (after_snapshot_) after_snapshot_();
      const auto kept = retire_session(state_dir_, job.session_id, snapshot);
      registry_.finish_close(job.session_id);
      spdlog::info("session {} closed; its checkpoint is kept as {}", job.session_id, kept.string());
      return ok_reply(job.id, {{"session", job.session_id}, {"kept", kept.string()}});
    }
    const auto file = save_session(state_dir_, *job.session);
    if (after_snapshot_) after_snapshot_();
    const CheckpointStatus status = job.session->book().checkpoint_status();
    spdlog::info("session {} saved to {} at {} env steps", job.session_id, file.string(), status.env_steps);
    return ok_reply(job.id, {{"session", job.session_id}, {"path", file.string()}, {"env_steps", status.env_steps}});
  } catch (const std::exception& e) {
    if (after_snapshot_) after_snapshot_();
    const bool closing = job.kind != Kind::save;
    if (closing) registry_.abort_close(job.session_id);  // a failed close changes nothing
    const std::string what = closing ? "close" : "save";
    spdlog::error("session {}: {} failed: {}", job.session_id, what, e.what());
    return error_reply(job.id, proto::code::kUnavailable,
                       "session " + job.session_id + ": " + what + " failed, " +
                           (closing ? "the session stays open" : "its previous checkpoints are intact") + ": " +
                           e.what());
  }
}

}  // namespace tcrl::service
