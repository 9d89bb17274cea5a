// The part of Agent::reconfigure every agent shares: a configure's changes worked out on a
// copy of the agent's config and checked, before the agent adopts them. Which settings are
// live, and what kind of change each is, is written in the config's field rows
// (agents/config_fields.h).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "agents/config_fields.h"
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
// value it has now. Throws ConfigError naming the first bad or fixed setting. A template
// in the header, so a new algorithm's config needs nothing here.
template <class Config>
Reconfiguration<Config> plan_reconfiguration(const Config& current, const Settings& changes, const std::string& algo,
                                             const std::string& start_key, float current_start) {
  Reconfiguration<Config> plan{current, changes, false};
  const std::vector<FieldDescription> rows = describe(current);
  for (const auto& [name, value] : changes) {
    const FieldDescription* row = find_field(rows, name);
    if (row == nullptr || !row->live) throw ConfigError(name, name + " cannot change on a live session");
    plan.exploration = plan.exploration || *row->live == LiveSetting::exploration;
  }
  const bool start_filled = plan.exploration && changes.count(start_key) == 0;
  if (start_filled) {
    // Six significant digits: the value as stats and the config show it, not float noise.
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", static_cast<double>(current_start));
    plan.applied[start_key] = std::strtod(text, nullptr);
  }
  try {
    apply_settings(plan.config, plan.applied, algo);
  } catch (const ConfigError& e) {
    if (!start_filled) throw;
    throw ConfigError(e.field(), std::string(e.what()) + " (" + start_key + " is the current value, " +
                                     to_text(plan.applied.at(start_key)) + ", unless configure gives it)");
  }
  return plan;
}

}  // namespace tcrl::agents
