#include "agents/live_settings.h"

#include "agents/agent_factory.h"
#include "agents/config_fields.h"

namespace tcrl::agents {

std::vector<std::string> live_setting_names(const std::string& algo) {
  std::vector<std::string> names = {"learning"};
  for (const FieldDescription& field : describe_config(algo, {})) {
    if (field.live) names.push_back(field.name);
  }
  return names;
}

void check_live_settings(const std::string& algo, const Settings& changes) {
  if (changes.empty()) {
    throw ConfigError("settings", "settings is empty: give at least one of " + join(live_setting_names(algo), ", "));
  }
  const std::vector<FieldDescription> rows = describe_config(algo, {});
  std::vector<std::string> fields;
  for (const FieldDescription& field : rows) fields.push_back(field.name);
  for (const auto& [name, value] : changes) {
    if (name == "learning") {
      if (!std::holds_alternative<bool>(value)) {
        throw ConfigError(name, "learning must be true or false, got " + to_text(value));
      }
      continue;
    }
    const FieldDescription* row = find_field(rows, name);
    if (row == nullptr) {
      throw ConfigError(name, "unknown setting '" + name + "' for " + algo + did_you_mean(name, fields) +
                                  "; a live " + algo + " session takes: " + join(live_setting_names(algo), ", "));
    }
    if (!row->live) {
      throw ConfigError(name, name + " cannot change on a live session: " + row->fixed_because +
                                  ". A live session takes: " + join(live_setting_names(algo), ", "));
    }
  }
}

}  // namespace tcrl::agents
