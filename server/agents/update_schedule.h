// When gradient steps are due; shared by every agent. The update-to-data ratio and the
// learning switch can change while a session runs (the configure op): the schedule then
// counts from the env step of the change, so a change never owes a burst of past steps.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

#include "nn/state_io.h"

namespace tcrl::agents {

class UpdateSchedule {
 public:
  // Gradient steps owed after env_steps transitions: updates_per_step per env step from the
  // step at which both learning_starts and batch transitions exist (or from the last
  // restart, if later), minus those already done. None while learning is off.
  std::int64_t owed(std::int64_t env_steps, int learning_starts, int batch, float updates_per_step,
                    std::int64_t gradient_steps) const {
    if (!learning_) return 0;
    const std::int64_t counted_after = std::max<std::int64_t>(std::max({learning_starts, batch, 1}) - 1, from_env_steps_);
    std::int64_t total = credited_;
    if (env_steps > counted_after) {
      total += static_cast<std::int64_t>(std::floor(static_cast<double>(env_steps - counted_after) * updates_per_step));
    }
    return std::max<std::int64_t>(0, total - gradient_steps);
  }

  // Counts from env_steps on, with kept_owed of the steps owed now still owed (a new ratio
  // keeps the current backlog; learning switched back on forgives it).
  void restart(std::int64_t env_steps, std::int64_t gradient_steps, std::int64_t kept_owed) {
    from_env_steps_ = env_steps;
    credited_ = gradient_steps + kept_owed;
  }

  // Offline passes (the train_offline op): steps more gradient steps owed at once, with no
  // env steps; nothing while learning is off.
  void credit(std::int64_t steps) {
    if (learning_) credited_ += steps;
  }

  bool learning() const { return learning_; }
  // Off: nothing is owed. Back on: counting restarts at env_steps with nothing owed.
  void set_learning(bool on, std::int64_t env_steps, std::int64_t gradient_steps) {
    if (on && !learning_) restart(env_steps, gradient_steps, 0);
    learning_ = on;
  }

  void save(nn::StateWriter& out) const {
    out.u64(learning_ ? 1 : 0);
    out.i64(from_env_steps_);
    out.i64(credited_);
  }
  // Throws std::runtime_error on values no schedule can hold.
  void load(nn::StateReader& in) {
    const std::uint64_t learning = in.u64();
    from_env_steps_ = in.i64();
    credited_ = in.i64();
    if (learning > 1 || from_env_steps_ < 0 || credited_ < 0) {
      throw std::runtime_error("checkpoint's gradient-step schedule is impossible");
    }
    learning_ = learning == 1;
  }

 private:
  bool learning_ = true;
  std::int64_t from_env_steps_ = 0;  // env steps counted only after this one
  std::int64_t credited_ = 0;        // gradient steps done or owed at from_env_steps_
};

}  // namespace tcrl::agents
