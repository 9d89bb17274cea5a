// Restores the state dir's sessions on a thread of its own, so the server answers while it
// reads their checkpoints: until a session is adopted, requests for it are answered
// `unavailable` with a retry hint (SessionRegistry::expect_restore).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "service/session_registry.h"

namespace tcrl::service {

class Restorer {
 public:
  // Finds the sessions to restore (checkpoint.h: sessions_to_restore) before returning.
  Restorer(std::filesystem::path state_dir, SessionRegistry& registry);
  // Stops after the session being read, then joins; the ones not read stay on disk as they are.
  ~Restorer();
  Restorer(const Restorer&) = delete;
  Restorer& operator=(const Restorer&) = delete;

  std::size_t to_restore() const { return ids_.size(); }
  // Waits until every session was read; how many came back.
  std::size_t wait();

 private:
  void run();

  std::filesystem::path state_dir_;
  SessionRegistry& registry_;
  std::vector<std::string> ids_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable done_cv_;
  bool done_ = false;
  std::size_t restored_ = 0;
  std::thread thread_;
};

}  // namespace tcrl::service
