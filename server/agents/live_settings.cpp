#include "agents/live_settings.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "agents/agent_factory.h"
#include "agents/config_fields.h"

namespace tcrl::agents {
namespace {

const std::map<std::string, LiveSetting>& live_table() {
  static const std::map<std::string, LiveSetting> table = {
      {"lr", LiveSetting::learning_rate},
      {"actor_lr", LiveSetting::learning_rate},
      {"critic_lr", LiveSetting::learning_rate},
      {"updates_per_step", LiveSetting::update_ratio},
      {"eps_start", LiveSetting::exploration},
      {"eps_end", LiveSetting::exploration},
      {"eps_decay_steps", LiveSetting::exploration},
      {"eps_schedule", LiveSetting::exploration},
      {"eps_decay", LiveSetting::exploration},
      {"noise_sigma", LiveSetting::exploration},
      {"noise_sigma_end", LiveSetting::exploration},
      {"noise_decay_steps", LiveSetting::exploration},
  };
  return table;
}

// Why a fixed setting is fixed, by its unprefixed name.
std::string why_fixed(const std::string& name) {
  static const std::map<std::string, std::string> reasons = [] {
    std::map<std::string, std::string> r;
    for (const char* n : {"hidden", "actor_hidden", "critic_hidden"}) {
      r[n] = "the nets, their targets and the optimiser's moments were built with these widths";
    }
    r["replay_capacity"] = "the replay buffer was allocated for this many transitions and holds the session's data";
    r["batch"] = "the mini-batch and loss buffers were allocated for it";
    for (const char* n : {"obs_scaling", "obs_low", "obs_high", "obs_clip", "obs_freeze_after", "reward_scale", "reward_scaling"}) {
      r[n] = "the replay buffer holds transitions scaled with it, and the nets learned on them: a change would mix "
             "two scales";
    }
    r["condition_on_discrete"] = "the DDPG head's input width depends on it";
    r["relabel_next_choice"] = "it is part of the learning rule the DDPG head's critic was trained with";
    for (const char* n : {"noise", "ou_theta", "ou_dt"}) {
      r[n] = "it is the kind of exploration process the actor streams run; noise_sigma and its schedule "
             "(noise_sigma_end, noise_decay_steps) set its size and can change";
    }
    r["learning_starts"] = "it only decides when learning begins; `learning` and updates_per_step control a live "
                           "session's learning";
    return r;
  }();
  const auto it = reasons.find(name);
  if (it != reasons.end()) return it->second;
  return "it is part of the learning rule (the targets, the loss or the target update) the session was created "
         "with; create a session to try another value";
}

std::string without_head_prefix(const std::string& name) {
  for (const char* prefix : {"dqn_", "ddpg_"}) {
    if (name.rfind(prefix, 0) == 0) return name.substr(std::string(prefix).size());
  }
  return name;
}

}  // namespace

std::optional<LiveSetting> live_setting(const std::string& name) {
  const auto it = live_table().find(name);
  if (it == live_table().end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> live_setting_names(const std::string& algo) {
  std::vector<std::string> names = {"learning"};
  const bool hybrid = find_algorithm(algo).action == ActionKind::hybrid;
  for (const FieldDescription& field : describe_config(algo, {})) {
    const std::string bare = hybrid ? without_head_prefix(field.name) : field.name;
    if (live_setting(bare)) names.push_back(field.name);
  }
  return names;
}

void check_live_settings(const std::string& algo, const Settings& changes) {
  if (changes.empty()) {
    throw ConfigError("settings", "settings is empty: give at least one of " + join(live_setting_names(algo), ", "));
  }
  std::vector<std::string> fields;
  for (const FieldDescription& field : describe_config(algo, {})) fields.push_back(field.name);
  const bool hybrid = find_algorithm(algo).action == ActionKind::hybrid;
  for (const auto& [name, value] : changes) {
    if (name == "learning") {
      if (!std::holds_alternative<bool>(value)) {
        throw ConfigError(name, "learning must be true or false, got " + to_text(value));
      }
      continue;
    }
    const bool known = std::find(fields.begin(), fields.end(), name) != fields.end();
    if (!known) {
      throw ConfigError(name, "unknown setting '" + name + "' for " + algo + did_you_mean(name, fields) +
                                  "; a live " +
                                  algo + " session takes: " + join(live_setting_names(algo), ", "));
    }
    const std::string bare = hybrid ? without_head_prefix(name) : name;
    if (!live_setting(bare)) {
      throw ConfigError(name, name + " cannot change on a live session: " + why_fixed(bare) +
                                  ". A live session takes: " + join(live_setting_names(algo), ", "));
    }
  }
}

template <class Config>
Reconfiguration<Config> plan_reconfiguration(const Config& current, const Settings& changes, const std::string& algo,
                                             const std::string& start_key, float current_start) {
  Reconfiguration<Config> plan{current, changes, false};
  for (const auto& [name, value] : changes) {
    const auto kind = live_setting(name);
    if (!kind) throw ConfigError(name, name + " cannot change on a live session");
    plan.exploration = plan.exploration || *kind == LiveSetting::exploration;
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

template Reconfiguration<DqnConfig> plan_reconfiguration(const DqnConfig&, const Settings&, const std::string&,
                                                         const std::string&, float);
template Reconfiguration<DdpgConfig> plan_reconfiguration(const DdpgConfig&, const Settings&, const std::string&,
                                                          const std::string&, float);

}  // namespace tcrl::agents
