// Which settings a running session may change (the configure op), and why the others are
// fixed for its life. Live: the learning rates, the update-to-data ratio and the
// exploration schedule (epsilon, or the noise scale and its decay), plus `learning` (on or
// off), which is the session's switch rather than a config field.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "agents/settings.h"

namespace tcrl::agents {

enum class LiveSetting { learning_rate, update_ratio, exploration };

// What kind of live setting name is (unprefixed: "lr", "noise_sigma"); none when it is
// fixed or unknown.
std::optional<LiveSetting> live_setting(const std::string& name);

// The live settings algo's sessions take, as configure names them (a hybrid's with their
// head's prefix), `learning` first.
std::vector<std::string> live_setting_names(const std::string& algo);

// Checks every name in changes before a session changes anything: `learning` must be a
// boolean; any other name must be one of algo's live settings. Throws ConfigError naming
// the setting and saying why it cannot change live (the nets' shapes, the replay buffer,
// the input scaling the stored transitions carry, the learning rule) or, for a name algo
// does not have, which ones it takes. Values are checked by the agent.
void check_live_settings(const std::string& algo, const Settings& changes);

// A reconfigure worked out but not applied yet, so a hybrid agent checks both heads before
// it changes either.
template <class Config>
struct Reconfiguration {
  Config config;             // the current config with the changes applied
  Settings applied;          // the changes, with the exploration's start filled in
  bool exploration = false;  // the exploration schedule restarts
};

// The part of Agent::reconfigure every agent shares: changes applied to a copy of current
// and validated. When they touch the exploration without start_key (eps_start,
// noise_sigma), the schedule restarts from current_start, the value it has now. Throws
// ConfigError naming the first bad or fixed setting.
template <class Config>
Reconfiguration<Config> plan_reconfiguration(const Config& current, const Settings& changes, const std::string& algo,
                                             const std::string& start_key, float current_start);

}  // namespace tcrl::agents
