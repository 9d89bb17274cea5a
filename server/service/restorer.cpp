#include "service/restorer.h"

#include <chrono>
#include <map>

#include <spdlog/spdlog.h>

#include "service/checkpoint.h"

namespace tcrl::service {

Restorer::Restorer(std::filesystem::path state_dir, SessionRegistry& registry)
    : state_dir_(std::move(state_dir)), registry_(registry), ids_(sessions_to_restore(state_dir_)) {
  std::map<std::string, std::string> owners;
  for (const auto& id : ids_) owners[id] = restoring_owner(state_dir_, id);
  registry_.expect_restore(owners);
  thread_ = std::thread([this] { run(); });
}

Restorer::~Restorer() {
  stop_ = true;
  thread_.join();
}

std::size_t Restorer::wait() {
  std::unique_lock lock(mutex_);
  done_cv_.wait(lock, [this] { return done_; });
  return restored_;
}

void Restorer::run() {
  const auto start = std::chrono::steady_clock::now();
  std::size_t restored = 0;
  for (const std::string& id : ids_) {
    if (!stop_ && restore_session(state_dir_, id, registry_)) ++restored;
    registry_.restore_done(id);
  }
  if (!ids_.empty()) {
    spdlog::info("restored {} of {} sessions from {} in {:.1f} s", restored, ids_.size(), state_dir_.string(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::lock_guard lock(mutex_);
  restored_ = restored;
  done_ = true;
  done_cv_.notify_all();
}

}  // namespace tcrl::service
