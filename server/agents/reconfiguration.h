// The part of Agent::reconfigure every agent shares: a configure's changes worked out on a
// copy of the agent's config and checked, before the agent adopts them. Which settings are
// live, and what kind of change each is, is written in the config's field rows
// (agents/config_fields.h).
#pragma once

#include <string>

#include "agents/settings.h"

namespace tcrl::agents {

// A reconfigure worked out but not applied yet, so a hybrid agent checks both heads before
// it changes either.
template <class Config>
struct Reconfiguration {
  Config config;             // the current config with the changes applied
  Settings applied;          // the changes, with the exploration's start filled in
  bool exploration = false;  // the exploration schedule restarts
};

// Changes applied to a copy of current and validated. When they touch the exploration
// without start_key (eps_start, noise_sigma), the schedule restarts from current_start, the
// value it has now. Throws ConfigError naming the first bad or fixed setting.
template <class Config>
Reconfiguration<Config> plan_reconfiguration(const Config& current, const Settings& changes, const std::string& algo,
                                             const std::string& start_key, float current_start);

}  // namespace tcrl::agents
