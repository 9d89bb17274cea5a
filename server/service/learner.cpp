#include "service/learner.h"

#include <algorithm>

#include <spdlog/spdlog.h>

namespace tcrl::service {

int Learner::default_threads() {
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores - 1);
}

Learner::Learner(SessionRegistry& registry, int threads) : registry_(registry) {
  threads_.reserve(static_cast<std::size_t>(std::max(1, threads)));
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { run(); });
}

Learner::~Learner() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;  // also read by learn_pending at every gradient step
  }
  wake_.notify_all();
  for (std::thread& thread : threads_) thread.join();
}

void Learner::notify() {
  {
    std::lock_guard lock(mutex_);
    work_ = std::min(work_ + 1, threads());
  }
  wake_.notify_one();
}

bool Learner::pass() {
  bool more = false;
  for (const auto& session : registry_.snapshot()) {
    if (stop_) return false;
    try {
      const Session::Turn turn = session->learn_pending(kStepsPerTurn, stop_);
      more = turn.more || more;
      // A session that keeps this thread busy may leave others for an idle thread: wake one
      // to look (it goes back to sleep when every session with work is taken).
      if (turn.more && threads() > 1) {
        std::lock_guard lock(mutex_);
        if (sleeping_ > 0 && work_ == 0) {
          work_ = 1;
          wake_.notify_one();
        }
      }
    } catch (const std::exception& e) {
      spdlog::error("learner: session {}: {}", session->info().id, e.what());
    }
  }
  return more;
}

void Learner::run() {
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      ++sleeping_;
      wake_.wait(lock, [this] { return stop_ || work_ > 0; });
      --sleeping_;
      if (stop_) return;
      --work_;
    }
    while (pass()) {
    }
    if (stop_) return;
  }
}

}  // namespace tcrl::service
