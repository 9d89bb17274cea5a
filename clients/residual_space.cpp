#include "clients/residual_space.h"

#include <algorithm>

#include "agents/config_fields.h"

namespace tcrl::clients {

ResidualSpace::ResidualSpace(envs::EnvSpec env) : env_(std::move(env)), agent_(env_) {
  if (env_.n_actions > 0) agent_.n_actions = 2 * kMaxDiscreteOffset + 1;
  for (std::size_t i = 0; i < env_.low.size(); ++i) {
    const double reach = kContinuousReach * (env_.high[i] - env_.low[i]);
    agent_.low[i] = -reach;
    agent_.high[i] = reach;
  }
  agent_.obs_dim += (env_.n_actions > 0 ? 1 : 0) + static_cast<int>(env_.low.size());
}

std::vector<double> ResidualSpace::agent_obs(const std::vector<double>& obs, const envs::EnvAction& incumbent) const {
  std::vector<double> out = obs;
  if (env_.n_actions > 0) out.push_back(incumbent.discrete);
  out.insert(out.end(), incumbent.continuous.begin(), incumbent.continuous.end());
  return out;
}

envs::EnvAction ResidualSpace::plant_action(const envs::EnvAction& incumbent, const envs::EnvAction& residual) const {
  envs::EnvAction a = incumbent;
  if (env_.n_actions > 0) {
    a.discrete = std::clamp(incumbent.discrete + residual.discrete - kMaxDiscreteOffset, 0, env_.n_actions - 1);
  }
  for (std::size_t i = 0; i < a.continuous.size(); ++i) {
    a.continuous[i] = std::clamp(incumbent.continuous[i] + residual.continuous.at(i), env_.low[i], env_.high[i]);
  }
  return a;
}

envs::EnvAction ResidualSpace::no_correction() const {
  envs::EnvAction none;
  if (env_.n_actions > 0) none.discrete = kMaxDiscreteOffset;
  none.continuous.assign(env_.low.size(), 0.0);
  return none;
}

agents::Settings ResidualSpace::with_incumbent_ranges(agents::Settings settings) const {
  const auto low = settings.find("obs_low"), high = settings.find("obs_high");
  if (low == settings.end() || high == settings.end()) return settings;
  std::vector<double> lows = agents::to_numbers(low->first, low->second);
  std::vector<double> highs = agents::to_numbers(high->first, high->second);
  const auto env_dim = static_cast<std::size_t>(env_.obs_dim);
  if (lows.size() != env_dim || highs.size() != env_dim) return settings;
  if (env_.n_actions > 0) {
    lows.push_back(0.0);
    highs.push_back(env_.n_actions - 1);
  }
  lows.insert(lows.end(), env_.low.begin(), env_.low.end());
  highs.insert(highs.end(), env_.high.begin(), env_.high.end());
  low->second = lows;
  high->second = highs;
  return settings;
}

}  // namespace tcrl::clients
