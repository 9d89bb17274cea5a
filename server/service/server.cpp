#include "service/server.h"

#include <spdlog/spdlog.h>

#include "service/checkpoint.h"

namespace tcrl::service {
Server::Server(ServerOptions options)
    : options_(std::move(options)),
      registry_(options_, [this] { mailbox_.wake(); }),
      learner_(options_.sync_learner ? nullptr : std::make_unique<Learner>(registry_)),
      writer_(options_.state_dir.empty()
                  ? nullptr
                  : std::make_unique<CheckpointWriter>(
                        options_.state_dir, registry_, mailbox_,
                        [this] {
                          if (learner_) learner_->notify();
                        },
                        options_.checkpoint_every_seconds)),
      handler_(options_, registry_, learner_.get(), writer_.get(), mailbox_),
      loop_(context_, options_, handler_, mailbox_),
      restorer_(options_.state_dir.empty() ? nullptr : std::make_unique<Restorer>(options_.state_dir, registry_)) {}

std::size_t Server::restored() { return restorer_ ? restorer_->wait() : 0; }

std::size_t Server::to_restore() const { return restorer_ ? restorer_->to_restore() : 0; }

bool Server::run(const std::atomic<bool>& stop) {
  loop_.run(stop);
  restorer_.reset();  // after the session it is reading: the others stay on disk as they are
  writer_.reset();   // the saves asked for are written (the learner gives way to each snapshot)
  learner_.reset();  // at its next gradient step: nothing trains while sessions are saved
  if (options_.state_dir.empty()) return true;
  const auto sessions = registry_.snapshot();
  std::size_t failed = 0;
  for (const auto& session : sessions) {
    try {
      save_session(options_.state_dir, *session);
    } catch (const std::exception& e) {
      ++failed;
      spdlog::error("cannot save session {}: {}", session->info().id, e.what());
    }
  }
  if (failed > 0) {
    spdlog::error("{} of {} sessions could not be saved to {}; their previous checkpoints are kept", failed,
                  sessions.size(), options_.state_dir);
    return false;
  }
  spdlog::info("{} sessions saved to {}", sessions.size(), options_.state_dir);
  return true;
}

}  // namespace tcrl::service
