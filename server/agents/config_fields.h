// Field tables for the algorithm configs: every field's name, help, range check,
// and parser. apply_settings() and validate() are the only ways configs are checked.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agents/config.h"
#include "agents/settings.h"

namespace tcrl::agents {

// What a live session's configure may change: the kind decides what the change restarts
// (agents/live_settings.h).
enum class LiveSetting { learning_rate, update_ratio, exploration };

// Why a setting that is not live is fixed, unless its row says otherwise.
inline const std::string kFixedByLearningRule =
    "it is part of the learning rule (the targets, the loss or the target update) the session was created with; "
    "create a session to try another value";

struct ConfigField {
  std::string name;
  std::string help;  // meaning, units and accepted range
  // Parses and stores; throws ConfigError naming the field as `name` (the name it has in
  // its table: a hybrid head's fields carry the head's prefix).
  std::function<void(const std::string& name, const SettingValue&)> assign;
  // What is wrong with the value, if anything, naming the field as `name`.
  std::function<std::optional<std::string>(const std::string& name)> check;
  std::function<std::string()> show;  // the current value as text
  // Whether configure may change it on a live session, and if not, why.
  std::optional<LiveSetting> live;
  std::string fixed_because = kFixedByLearningRule;

  ConfigField&& changes_live(LiveSetting kind) && {
    live = kind;
    return std::move(*this);
  }
  ConfigField&& fixed_by(std::string reason) && {
    fixed_because = std::move(reason);
    return std::move(*this);
  }
};

// A list of numbers from a typed list, one number, or text such as "64,64"; throws
// ConfigError naming the setting when it is none of these.
std::vector<double> to_numbers(const std::string& name, const SettingValue& value);

std::vector<ConfigField> config_fields(DqnConfig& config);
std::vector<ConfigField> config_fields(TcDqnConfig& config);
std::vector<ConfigField> config_fields(DdpgConfig& config);
std::vector<ConfigField> config_fields(TcDdpgConfig& config);
std::vector<ConfigField> config_fields(HybridConfig& config);
std::vector<ConfigField> config_fields(TcHybridConfig& config);

// Applies settings to config, checking each one; throws ConfigError naming the first bad
// field (unknown name, wrong type, out of range), leaving config unspecified on error.
template <class Config>
void apply_settings(Config& config, const Settings& settings, const std::string& algo);

// Throws ConfigError naming the first field out of range, or an inconsistent pair.
template <class Config>
void validate(const Config& config);

struct FieldDescription {
  std::string name;
  std::string value;  // the current value as text
  std::string help;   // meaning and accepted range
  std::optional<LiveSetting> live;  // as the field's row says
  std::string fixed_because;
};

// Every field, in table order.
template <class Config>
std::vector<FieldDescription> describe(const Config& config);

}  // namespace tcrl::agents
