// The asynchronous learner: one thread that trains every session's owed gradient steps
// while the network thread answers, publishing each session's policy after its steps.
// Stopping it (the destructor) takes at most one gradient step of one session.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "service/session_registry.h"

namespace tcrl::service {

class Learner {
 public:
  // Gradient steps one session gets before the learner moves to the next.
  static constexpr std::int64_t kStepsPerTurn = 16;

  explicit Learner(SessionRegistry& registry);
  ~Learner();  // stops and joins the thread
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // Wakes the learner: a transition was queued, or a snapshot let go of a session.
  void notify();

 private:
  void run();

  SessionRegistry& registry_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<bool> stop_{false};
  bool work_ = false;
  std::thread thread_;
};

}  // namespace tcrl::service
