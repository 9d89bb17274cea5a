#include "service/learner.h"

#include <spdlog/spdlog.h>

namespace tcrl::service {

Learner::Learner(SessionRegistry& registry) : registry_(registry), thread_([this] { run(); }) {}

Learner::~Learner() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;  // also read by learn_pending at every gradient step
  }
  wake_.notify_one();
  thread_.join();
}

void Learner::notify() {
  {
    std::lock_guard lock(mutex_);
    work_ = true;
  }
  wake_.notify_one();
}

void Learner::run() {
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || work_; });
      if (stop_) return;
      work_ = false;
    }
    bool more = true;
    while (more) {
      more = false;
      for (const auto& session : registry_.snapshot()) {
        try {
          more = session->learn_pending(kStepsPerTurn, stop_).more || more;
        } catch (const std::exception& e) {
          spdlog::error("learner: session {}: {}", session->info().id, e.what());
        }
      }
      if (stop_) return;
    }
  }
}

}  // namespace tcrl::service
