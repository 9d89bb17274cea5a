// Learning a correction to the plant's incumbent controller (--residual): the agent sees
// the observation with the incumbent's action appended, and its action is an offset the
// plant receives on top of the incumbent's. A discrete choice moves the incumbent's by
// -1, 0 or +1 (three choices, clamped to the env's range); a continuous action adds at
// most half the action's range either way (clamped to the env's bounds). So zero moves
// keep the incumbent's day, and what is learned is where to depart from it.
// docs/ALGORITHMS.md, "Residual learning", says why and what it measured.
#pragma once

#include <vector>

#include "agents/settings.h"
#include "envs/environment.h"

namespace tcrl::clients {

// The residual action space and observation of an env, and how a residual action and
// the incumbent's make the action the plant receives.
class ResidualSpace {
 public:
  static constexpr int kMaxDiscreteOffset = 1;
  static constexpr double kContinuousReach = 0.5;  // of the action's range, each way

  explicit ResidualSpace(envs::EnvSpec env);
  // What the agent learns on: the residual action space, the observation with the
  // incumbent's action appended (its discrete choice as a number, then its continuous values).
  const envs::EnvSpec& agent_spec() const { return agent_; }
  std::vector<double> agent_obs(const std::vector<double>& obs, const envs::EnvAction& incumbent) const;
  // The plant's action: the incumbent's moved by the residual, inside the env's bounds.
  envs::EnvAction plant_action(const envs::EnvAction& incumbent, const envs::EnvAction& residual) const;
  // The residual that moves nothing: the plant receives the incumbent's action as it is (a
  // guard rail's fallback in the residual space).
  envs::EnvAction no_correction() const;
  // Settings whose declared observation ranges (obs_low, obs_high) cover the env's
  // observation get the incumbent's action's ranges appended (its choices 0..n-1, its
  // bounds), so they cover the agent's; other settings come back unchanged.
  agents::Settings with_incumbent_ranges(agents::Settings settings) const;

 private:
  envs::EnvSpec env_, agent_;
};

}  // namespace tcrl::clients
