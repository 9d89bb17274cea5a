// The algorithms' config tables: every field's row (name, help, range, and whether it is
// live: agents/settings_schema.h). apply_settings() and validate() are the only ways
// configs are checked.
#pragma once

#include <functional>
#include <optional>
#include <string>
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

// The field of that name, or null.
inline const FieldDescription* find_field(const std::vector<FieldDescription>& fields, const std::string& name) {
  for (const FieldDescription& field : fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

}  // namespace tcrl::agents
