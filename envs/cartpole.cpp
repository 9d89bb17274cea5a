#include "envs/cartpole.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::envs {

CartPole::State CartPole::reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.seed(*seed);
  std::uniform_real_distribution<double> uniform(-kResetBound, kResetBound);
  State start;
  for (double& v : start) v = uniform(rng_);
  set_state(start);
  return state_;
}

void CartPole::set_state(const State& state) {
  state_ = state;
  elapsed_steps_ = 0;
  terminated_before_ = false;
}

CartPole::Step CartPole::step(int action) {
  if (action != 0 && action != 1) {
    throw std::invalid_argument("cart-pole action must be 0 or 1, got " + std::to_string(action));
  }
  auto [x, x_dot, theta, theta_dot] = state_;
  const double force = action == 1 ? kForceMag : -kForceMag;
  const double costheta = std::cos(theta);
  const double sintheta = std::sin(theta);
  const double temp = (force + kPoleMassLength * (theta_dot * theta_dot) * sintheta) / kTotalMass;
  const double thetaacc =
      (kGravity * sintheta - costheta * temp) /
      (kLength * (4.0 / 3.0 - kMassPole * (costheta * costheta) / kTotalMass));
  const double xacc = temp - kPoleMassLength * thetaacc * costheta / kTotalMass;
  x = x + kTau * x_dot;
  x_dot = x_dot + kTau * xacc;
  theta = theta + kTau * theta_dot;
  theta_dot = theta_dot + kTau * thetaacc;
  state_ = {x, x_dot, theta, theta_dot};
  ++elapsed_steps_;

  Step result;
  result.obs = state_;
  result.terminated = x < -kXThreshold || x > kXThreshold || theta < -kThetaThreshold ||
                      theta > kThetaThreshold;
  // Gymnasium: 1 for every step up to and including the one that terminates, 0 after.
  result.reward = terminated_before_ ? 0.0 : 1.0;
  if (result.terminated) terminated_before_ = true;
  result.truncated = elapsed_steps_ >= kMaxEpisodeSteps;
  return result;
}

}  // namespace tcrl::envs
