#include "agents/reconfiguration.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "agents/config_fields.h"

namespace tcrl::agents {

template <class Config>
Reconfiguration<Config> plan_reconfiguration(const Config& current, const Settings& changes, const std::string& algo,
                                             const std::string& start_key, float current_start) {
  Reconfiguration<Config> plan{current, changes, false};
  const std::vector<FieldDescription> rows = describe(current);
  for (const auto& [name, value] : changes) {
    const auto row = std::find_if(rows.begin(), rows.end(), [&](const FieldDescription& f) { return f.name == name; });
    if (row == rows.end() || !row->live) throw ConfigError(name, name + " cannot change on a live session");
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

template Reconfiguration<DqnConfig> plan_reconfiguration(const DqnConfig&, const Settings&, const std::string&,
                                                         const std::string&, float);
template Reconfiguration<DdpgConfig> plan_reconfiguration(const DdpgConfig&, const Settings&, const std::string&,
                                                          const std::string&, float);

}  // namespace tcrl::agents
