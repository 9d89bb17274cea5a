#include "service/learner.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

namespace tcrl::service {
namespace {

// The long-step lane's threads run at this nice value, so the network thread and the
// short-step threads get a core first when there are fewer cores than busy threads.
constexpr int kLongStepNice = 10;

}  // namespace

int Learner::default_threads() {
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores - 1);
}

int Learner::default_long_step_threads(int threads) { return std::max(1, threads / 2); }

Learner::Learner(SessionRegistry& registry, int threads, int long_step_threads) : registry_(registry) {
  quick_.threads = std::max(1, threads);
  long_.threads = std::max(1, long_step_threads);
  long_.long_steps = true;
  threads_.reserve(static_cast<std::size_t>(quick_.threads + long_.threads));
  for (int i = 0; i < quick_.threads; ++i) threads_.emplace_back([this] { run(quick_); });
  for (int i = 0; i < long_.threads; ++i) threads_.emplace_back([this] { run(long_); });
}

Learner::~Learner() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;  // also read by learn_pending at every gradient step
  }
  quick_.wake.notify_all();
  long_.wake.notify_all();
  for (std::thread& thread : threads_) thread.join();
}

void Learner::wake_one_locked(Lane& lane) {
  if (lane.work < lane.threads) ++lane.work;
  lane.wake.notify_one();
}

void Learner::notify() {
  std::lock_guard lock(mutex_);
  wake_one_locked(quick_);
  wake_one_locked(long_);
}

void Learner::run_soon(std::function<void()> job) {
  std::lock_guard lock(mutex_);
  jobs_.push_back(std::move(job));
  jobs_waiting_ = jobs_.size();
  wake_one_locked(quick_);
}

void Learner::run_jobs() {
  // Called before every session's turn: without a job it takes no lock, so the network
  // thread's notify() does not wait for the pool's passes.
  while (jobs_waiting_.load() > 0) {
    std::function<void()> job;
    {
      std::lock_guard lock(mutex_);
      if (stop_ || jobs_.empty()) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
      jobs_waiting_ = jobs_.size();
    }
    job();
  }
}

bool Learner::pass(Lane& lane) {
  bool more = false;
  for (const auto& session : registry_.snapshot()) {
    if (stop_) return false;
    if (!lane.long_steps) run_jobs();
    if (session->long_steps() != lane.long_steps) continue;
    try {
      const Session::Turn turn =
          session->learn_pending(lane.long_steps ? std::chrono::microseconds(0) : kTurn, stop_);
      if (!turn.more) continue;
      Lane& now = session->long_steps() ? long_ : quick_;
      if (&now != &lane) {  // its steps turned out long (or short): the other lane takes it on
        std::lock_guard lock(mutex_);
        wake_one_locked(now);
        continue;
      }
      more = true;
      // A session that keeps this thread busy may leave others for an idle thread: wake one
      // to look (it goes back to sleep when every session with work is taken).
      if (lane.threads > 1) {
        std::lock_guard lock(mutex_);
        if (lane.sleeping > 0 && lane.work == 0) wake_one_locked(lane);
      }
    } catch (const std::exception& e) {
      spdlog::error("learner: session {}: {}", session->info().id, e.what());
    }
  }
  return more;
}

void Learner::run(Lane& lane) {
  if (lane.long_steps && ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), kLongStepNice) != 0) {
    spdlog::debug("learner: the long-step lane keeps the normal CPU priority: {}", std::strerror(errno));
  }
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      ++lane.sleeping;
      lane.wake.wait(lock, [&] { return stop_ || lane.work > 0; });
      --lane.sleeping;
      if (stop_) return;
      --lane.work;
    }
    if (!lane.long_steps) run_jobs();
    while (pass(lane)) {
    }
    if (stop_) return;
  }
}

}  // namespace tcrl::service
