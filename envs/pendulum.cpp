#include "envs/pendulum.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::envs {

double Pendulum::angle_normalize(double x) {
  const double period = 2 * kPi;
  double mod = std::fmod(x + kPi, period);
  if (mod != 0.0) {
    if ((period < 0) != (mod < 0)) mod += period;
  } else {
    mod = std::copysign(0.0, period);
  }
  return mod - kPi;
}

std::array<double, Pendulum::kObsDim> Pendulum::reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.seed(*seed);
  std::uniform_real_distribution<double> theta(-kPi, kPi);
  std::uniform_real_distribution<double> theta_dot(-1.0, 1.0);
  const double th = theta(rng_);
  set_state({th, theta_dot(rng_)});
  return observation();
}

void Pendulum::set_state(const State& state) {
  state_ = state;
  elapsed_steps_ = 0;
}

std::array<double, Pendulum::kObsDim> Pendulum::observation() const {
  return {std::cos(state_[0]), std::sin(state_[0]), state_[1]};
}

Pendulum::Step Pendulum::step(double torque) {
  if (!std::isfinite(torque)) {
    throw std::invalid_argument("pendulum torque must be finite, got " + std::to_string(torque));
  }
  const auto [th, thdot] = state_;
  const double u = std::clamp(torque, -kMaxTorque, kMaxTorque);
  const double th_norm = angle_normalize(th);
  const double costs = th_norm * th_norm + 0.1 * (thdot * thdot) + 0.001 * (u * u);
  double newthdot = thdot + (3 * kGravity / (2 * kLength) * std::sin(th) +
                             3.0 / (kMass * (kLength * kLength)) * u) *
                                kDt;
  newthdot = std::clamp(newthdot, -kMaxSpeed, kMaxSpeed);
  const double newth = th + newthdot * kDt;
  state_ = {newth, newthdot};
  ++elapsed_steps_;

  Step result;
  result.obs = observation();
  result.reward = -costs;
  result.truncated = elapsed_steps_ >= kMaxEpisodeSteps;
  return result;
}

}  // namespace tcrl::envs
