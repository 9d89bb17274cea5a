// The asynchronous learner: pools of threads that train the sessions' owed gradient steps
// while the network thread answers, publishing each session's policy after its steps.
// Sessions train in parallel, each on at most one thread at a time (a turn holds the
// session's learn lock; a thread that finds it taken moves on), so each keeps its own
// update-to-data ratio exactly.
//
// A turn lasts at most kTurn (and at least one gradient step). One gradient step of a wide
// net can last seconds, longer than a plant's control period, so sessions whose steps are
// long (SessionLearning::long_steps) train in a lane of their own: --long-step-threads
// threads at a lower CPU priority, one gradient step a turn. The other threads never wait
// behind such a step, so a small plant session keeps its pace while a wide one trains,
// online or offline. Stopping the pools (the destructor) takes at most one gradient step
// of each thread's session.
//
// The short-step threads also run jobs handed to them (a planning session's plan for a
// step, service/ops/feed_ops.cpp): before their next turn, so a job waits at most one turn.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "service/session_registry.h"

namespace tcrl::service {

class Learner {
 public:
  // The longest a turn on a session with short steps goes on before its thread moves to
  // the next session (a turn always takes at least one gradient step).
  static constexpr std::chrono::microseconds kTurn{2000};
  // The default pool: every core but the network thread's, at least one.
  static int default_threads();
  // The default long-step lane: half the pool, at least one thread.
  static int default_long_step_threads(int threads);

  Learner(SessionRegistry& registry, int threads, int long_step_threads);
  ~Learner();  // stops and joins the threads
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  int threads() const { return quick_.threads; }
  int long_step_threads() const { return long_.threads; }
  // Wakes a thread: a transition was queued, or a snapshot or change let go of a session.
  void notify();
  // Any thread: a short-step thread runs job before its next turn, oldest first. Jobs not
  // begun when the pools stop are dropped (whoever waits for them is answered at shutdown).
  void run_soon(std::function<void()> job);

 private:
  // The threads of one kind of session, and their wake-ups.
  struct Lane {
    bool long_steps = false;  // trains the sessions whose steps are long, one step a turn
    int threads = 0;
    std::condition_variable wake;
    int work = 0;      // notifications not yet taken by a thread (under mutex_)
    int sleeping = 0;  // threads waiting for work (under mutex_)
  };
  void run(Lane& lane);
  // One pass over the lane's sessions; true when any still has work.
  bool pass(Lane& lane);
  // Under mutex_: wakes one of lane's threads if one sleeps and none is already woken.
  void wake_one_locked(Lane& lane);
  // Runs the jobs handed over so far (a short-step thread, between turns).
  void run_jobs();

  SessionRegistry& registry_;
  std::mutex mutex_;
  std::atomic<bool> stop_{false};
  Lane quick_, long_;
  std::deque<std::function<void()>> jobs_;  // under mutex_
  std::atomic<std::size_t> jobs_waiting_{0};  // jobs_.size(), written under mutex_, read without it
  std::vector<std::thread> threads_;
};

}  // namespace tcrl::service
