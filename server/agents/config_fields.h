// The algorithms' config tables: every field's row (name, help, range, and whether it is
// live: agents/settings_schema.h). apply_settings() and validate() are the only ways
// configs are checked.
//
// An algorithm brings its config's rows and checks as two overloads found by argument-
// dependent lookup, in its own .cpp: config_fields(Config&), the rows, and
// consistency_error(const Config&), the pairs of fields that must agree. The templates
// below then apply, validate and describe it.
#pragma once

#include <algorithm>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agents/config.h"
#include "agents/settings.h"
#include "agents/settings_schema.h"

namespace tcrl::agents {

std::vector<ConfigField> config_fields(DqnConfig& config);
std::vector<ConfigField> config_fields(TcDqnConfig& config);
std::vector<ConfigField> config_fields(DdpgConfig& config);
std::vector<ConfigField> config_fields(TcDdpgConfig& config);
std::vector<ConfigField> config_fields(HybridConfig& config);
std::vector<ConfigField> config_fields(TcHybridConfig& config);
std::vector<ConfigField> config_fields(MpcConfig& config);  // agents/mpc_config.cpp

// The field and the reason, when fields that must agree do not; checked after each field's
// own range. A TC config is checked as the config it extends.
using ConsistencyError = std::optional<std::pair<std::string, std::string>>;
ConsistencyError consistency_error(const DqnConfig& config);
ConsistencyError consistency_error(const DdpgConfig& config);
ConsistencyError consistency_error(const HybridConfig& config);
ConsistencyError consistency_error(const TcHybridConfig& config);
ConsistencyError consistency_error(const MpcConfig& config);

// The input-scaling rows every algorithm has, and what is wrong with them on their own
// (their sizes against obs_dim are checked by the InputScaler that uses them).
void add_input_fields(std::vector<ConfigField>& fields, InputConfig& input);
ConsistencyError input_error(const InputConfig& input);

// Throws ConfigError for a setting no row of fields names, with the names it may have meant.
[[noreturn]] void throw_unknown_field(const std::string& name, const std::vector<ConfigField>& fields,
                                      const std::string& algo);

// Throws ConfigError naming the first field out of range, or an inconsistent pair.
template <class Config>
void validate(const Config& config) {
  Config copy = config;
  for (const ConfigField& field : config_fields(copy)) {
    if (auto error = field.check(field.name)) throw ConfigError(field.name, *error);
  }
  if (auto error = consistency_error(config)) throw ConfigError(error->first, error->second);
}

// Applies settings to config, checking each one; throws ConfigError naming the first bad
// field (unknown name, wrong type, out of range), leaving config unspecified on error.
template <class Config>
void apply_settings(Config& config, const Settings& settings, const std::string& algo) {
  const auto fields = config_fields(config);
  for (const auto& setting : settings) {  // not a structured binding: clang 14 cannot capture one
    const std::string& name = setting.first;
    const auto row = std::find_if(fields.begin(), fields.end(), [&](const ConfigField& f) { return f.name == name; });
    if (row == fields.end()) throw_unknown_field(name, fields, algo);
    row->assign(row->name, setting.second);
  }
  validate(config);
}

struct FieldDescription {
  std::string name;
  std::string value;  // the current value as text
  std::string help;   // meaning and accepted range
  std::optional<LiveSetting> live;  // as the field's row says
  std::string fixed_because;
};

// Every field, in table order.
template <class Config>
std::vector<FieldDescription> describe(const Config& config) {
  Config copy = config;
  std::vector<FieldDescription> out;
  for (const ConfigField& field : config_fields(copy)) {
    out.push_back({field.name, field.show(), field.help, field.live, field.live ? std::string() : field.fixed_because});
  }
  return out;
}

// The field of that name, or null.
inline const FieldDescription* find_field(const std::vector<FieldDescription>& fields, const std::string& name) {
  for (const FieldDescription& field : fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

}  // namespace tcrl::agents
