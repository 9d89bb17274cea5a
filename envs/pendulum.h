// Pendulum-v1 with Gymnasium's constants and update order (torque clipping, speed
// clipping, angle normalisation in the cost) and 200-step time limit, in double
// precision. No I/O.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>

#include "envs/step_result.h"

namespace tcrl::envs {

class Pendulum {
 public:
  static constexpr int kObsDim = 3;  // cos(theta), sin(theta), theta_dot
  static constexpr int kMaxEpisodeSteps = 200;
  static constexpr double kMaxSpeed = 8.0;
  static constexpr double kMaxTorque = 2.0;
  static constexpr double kDt = 0.05;
  static constexpr double kGravity = 10.0;
  static constexpr double kMass = 1.0;
  static constexpr double kLength = 1.0;
  static constexpr double kPi = 3.14159265358979323846;

  using State = std::array<double, 2>;  // theta, theta_dot
  using Step = StepResult<kObsDim>;

  // Starts an episode with theta uniform in [-pi, pi] and theta_dot in [-1, 1].
  // A seed reseeds the generator; without one the generator continues.
  std::array<double, kObsDim> reset(std::optional<std::uint64_t> seed = std::nullopt);

  // Starts an episode from exactly this state.
  void set_state(const State& state);

  // Applies a torque, clipped to [-2, 2]; throws std::invalid_argument if not finite.
  Step step(double torque);

  const State& state() const { return state_; }
  std::array<double, kObsDim> observation() const;
  int elapsed_steps() const { return elapsed_steps_; }

  // Python's ((x + pi) % (2 pi)) - pi, with Python's floor-mod semantics.
  static double angle_normalize(double x);

 private:
  State state_{};
  int elapsed_steps_ = 0;
  std::mt19937_64 rng_{0};
};

}  // namespace tcrl::envs
