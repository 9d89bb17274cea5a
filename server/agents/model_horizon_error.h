// How far a plant model (agents/plant_model.h) drifts over a plan's horizon: the mpc
// agent's multi-step error, beside the one-step error the model keeps itself. It holds the
// last `horizon` transitions of the current episode; each time it holds that many, it
// rolls the model out open loop from the first one's observation with the actions the plant
// received, the exogenous components taken from what happened (as a perfect forecast would
// give them), and compares the last predicted observation, and the summed learned reward,
// with what came. The rollout uses the model as it is then, which has learned the window's
// earlier transitions. An episode's end starts the window over: a rollout never crosses it.
//
// The errors are root-mean-square over the windows, exponentially weighted so that about
// the last 20 count (the model of a month ago is not today's). Checkpoints do not keep
// them: a restored session measures afresh.
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "agents/action.h"
#include "agents/plant_model.h"

namespace tcrl::agents {

class ModelHorizonError {
 public:
  // Each window's weight in the mean shrinks by this per later window: about the last 20 count.
  static constexpr double kWindowWeight = 0.95;

  // horizon >= 1; exogenous: indices below obs_dim. Throws std::invalid_argument otherwise.
  ModelHorizonError(int obs_dim, int horizon, std::vector<int> exogenous);

  // A transition as the model learns it (the reward's learned part); episode_ends: it was
  // the episode's last. Measures a window when it completes one.
  void record(const LinearPlantModel& model, std::span<const float> obs, const Action& action, float reward,
              std::span<const float> next_obs, bool episode_ends);

  // Forgets every window measured and the one being filled (a restored session's model).
  void restart();

  int horizon() const { return horizon_; }
  std::int64_t windows() const { return windows_; }
  // Per observation component (the exogenous ones 0), then the learned reward's sum over the
  // window; empty before the first window.
  std::vector<double> rmse() const;

 private:
  struct Step {
    std::vector<float> obs;
    Action action;
    float reward;
    std::vector<float> next_obs;
  };
  void measure(const LinearPlantModel& model);

  int obs_dim_;
  int horizon_;
  std::vector<int> exogenous_;
  std::deque<Step> window_;
  std::vector<double> squared_;  // weighted sums, obs_dim + 1
  double weight_ = 0.0;
  std::int64_t windows_ = 0;
};

}  // namespace tcrl::agents
