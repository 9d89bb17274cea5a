// The asynchronous learner: a pool of threads that train the sessions' owed gradient steps
// while the network thread answers, publishing each session's policy after its steps.
// Sessions train in parallel, each on at most one thread at a time (a turn holds the
// session's learn lock; a thread that finds it taken moves on), so each keeps its own
// update-to-data ratio exactly. Stopping the pool (the destructor) takes at most one
// gradient step of each thread's session.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "service/session_registry.h"

namespace tcrl::service {

class Learner {
 public:
  // Gradient steps one session gets before its thread moves to the next.
  static constexpr std::int64_t kStepsPerTurn = 16;
  // The default pool: every core but the network thread's, at least one.
  static int default_threads();

  Learner(SessionRegistry& registry, int threads);
  ~Learner();  // stops and joins the threads
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  int threads() const { return static_cast<int>(threads_.size()); }
  // Wakes a thread: a transition was queued, or a snapshot or change let go of a session.
  void notify();

 private:
  void run();
  // One pass over every session; true when any still has work.
  bool pass();

  SessionRegistry& registry_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<bool> stop_{false};
  int work_ = 0;      // notifications not yet taken by a thread (under mutex_)
  int sleeping_ = 0;  // threads waiting for work (under mutex_)
  std::vector<std::thread> threads_;
};

}  // namespace tcrl::service
