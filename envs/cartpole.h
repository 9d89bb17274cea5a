// CartPole-v1 with Gymnasium's constants, explicit Euler update order, reward rule and
// 500-step time limit, in double precision. No I/O.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>

#include "envs/step_result.h"

namespace tcrl::envs {

class CartPole {
 public:
  static constexpr int kObsDim = 4;
  static constexpr int kNumActions = 2;  // 0 pushes left, 1 pushes right
  static constexpr int kMaxEpisodeSteps = 500;

  static constexpr double kGravity = 9.8;
  static constexpr double kMassCart = 1.0;
  static constexpr double kMassPole = 0.1;
  static constexpr double kTotalMass = kMassPole + kMassCart;
  static constexpr double kLength = 0.5;  // half the pole's length
  static constexpr double kPoleMassLength = kMassPole * kLength;
  static constexpr double kForceMag = 10.0;
  static constexpr double kTau = 0.02;  // seconds between updates
  static constexpr double kThetaThreshold = 12 * 2 * 3.14159265358979323846 / 360;
  static constexpr double kXThreshold = 2.4;
  static constexpr double kResetBound = 0.05;

  using State = std::array<double, kObsDim>;  // x, x_dot, theta, theta_dot
  using Step = StepResult<kObsDim>;

  // Starts an episode from a state drawn uniformly from [-0.05, 0.05]^4. A seed
  // reseeds the generator; without one the generator continues.
  State reset(std::optional<std::uint64_t> seed = std::nullopt);

  // Starts an episode from exactly this state.
  void set_state(const State& state);

  // Applies action 0 or 1; throws std::invalid_argument for any other action.
  Step step(int action);

  const State& state() const { return state_; }
  int elapsed_steps() const { return elapsed_steps_; }

 private:
  State state_{};
  int elapsed_steps_ = 0;
  bool terminated_before_ = false;
  std::mt19937_64 rng_{0};
};

}  // namespace tcrl::envs
