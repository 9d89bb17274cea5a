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

struct ConfigField {
  std::string name;
  std::string help;        // meaning, units and accepted range
  std::function<void(const SettingValue&)> assign;  // parses and stores; throws ConfigError
  std::function<std::optional<std::string>()> check;  // what is wrong with the value, if anything
  std::function<std::string()> show;                  // the current value as text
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
};

// Every field, in table order.
template <class Config>
std::vector<FieldDescription> describe(const Config& config);

}  // namespace tcrl::agents
