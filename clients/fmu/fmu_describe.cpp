#include "clients/fmu/fmu_describe.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace tcrl::fmu {
namespace {

std::string quoted(const std::string& name) {
  // A TOML bare key takes letters, digits, '_' and '-'; anything else is quoted.
  const bool bare = !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-';
  });
  return bare ? name : "\"" + name + "\"";
}

std::string number(double x) {
  std::ostringstream out;
  out << std::setprecision(10) << x;
  std::string text = out.str();
  if (text.find_first_of(".eEn") == std::string::npos) text += ".0";
  return text;
}

// The declared bounds, or a placeholder that the comment flags.
std::string range_of(const ScalarVariable& v, bool& guessed) {
  guessed = !(v.min && v.max);
  const double low = v.min.value_or(0.0), high = v.max.value_or(v.min ? *v.min + 1.0 : 1.0);
  std::string text = "[";  // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a + chain here
  text += number(low);
  text += ", ";
  text += number(high);
  text += "]";
  return text;
}

std::string variable_table(const ModelDescription& d) {
  std::size_t width = 4;
  for (const auto& v : d.variables) width = std::max(width, v.name.size());
  std::ostringstream out;
  out << d.model_name << " (FMI 2.0 co-simulation, model identifier " << d.model_identifier << ")\n";
  if (d.start_time || d.stop_time || d.step_size) {
    out << "default experiment: start " << (d.start_time ? number(*d.start_time) : "-") << ", stop "
        << (d.stop_time ? number(*d.stop_time) : "-") << ", step " << (d.step_size ? number(*d.step_size) : "-") << "\n";
  }
  out << "\n" << std::left << std::setw(static_cast<int>(width) + 2) << "name" << std::setw(21) << "causality"
      << std::setw(12) << "variability" << std::setw(12) << "type" << std::setw(10) << "unit" << std::setw(10) << "start"
      << "description\n";
  for (const auto& v : d.variables) {
    out << std::setw(static_cast<int>(width) + 2) << v.name << std::setw(21) << v.causality << std::setw(12)
        << v.variability << std::setw(12) << type_name(v.type) << std::setw(10) << (v.unit.empty() ? "-" : v.unit)
        << std::setw(10) << v.start.value_or("-") << v.description << "\n";
  }
  return out.str();
}

}  // namespace

std::string describe_variables(const ModelDescription& d) {
  std::string text = variable_table(d), commented;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) commented += (line.empty() ? "#" : "# " + line) + "\n";
  return commented;
}

std::string starter_map(const ModelDescription& d, const std::string& fmu_name) {
  std::ostringstream out;
  out << "# A starter map for " << fmu_name << " (tcrl-fmu --describe). Edit it, then:\n"
      << "#   tcrl-fmu --fmu " << fmu_name << " --map THIS_FILE\n"
      << "# Ranges marked \"check\" are placeholders: the FMU declares no min and max for them.\n\n";
  out << "step = " << (d.step_size ? number(*d.step_size) : "1.0  # check: the FMU gives no stepSize") << "\n";
  if (d.stop_time) {
    const double step = d.step_size.value_or(1.0);
    out << "episode_steps = " << std::max<long>(1, std::lround((*d.stop_time - d.start_time.value_or(0.0)) / step)) << "\n";
  } else {
    out << "episode_steps = 100  # check: the FMU gives no stopTime\n";
  }
  const ScalarVariable* reward = nullptr;
  for (const auto& v : d.variables) {
    if (v.causality == "output" && v.numeric() && v.name.find("reward") != std::string::npos) reward = &v;
  }
  out << "reward = \"" << (reward ? reward->name : "0") << "\""
      << (reward ? "" : "  # check: an output's name or a formula, such as \"-(P_el*price) - 4*max(0, T_zone-24)\"") << "\n";
  out << "\nobservation = [\n";
  for (const auto& v : d.variables) {
    if (v.causality != "output" || !v.numeric() || &v == reward) continue;
    bool guessed = false;
    const std::string range = range_of(v, guessed);
    out << "  { name = \"" << v.name << "\", range = " << range << " },"
        << (guessed ? "  # check the range" : "") << (v.unit.empty() ? "" : (guessed ? ", " : "  # ") + v.unit) << "\n";
  }
  out << "]\n\n[action]\n";
  bool any_discrete = false;
  std::vector<std::string> continuous;
  for (const auto& v : d.variables) {
    if (v.causality != "input" || !v.numeric()) continue;
    if (v.type == VariableType::real) {
      bool guessed = false;
      const std::string range = range_of(v, guessed);
      continuous.push_back("  { name = \"" + v.name + "\", range = " + range + " }," + (guessed ? "  # check the range" : ""));
    } else if (!any_discrete) {
      any_discrete = true;
      const std::string values = v.type == VariableType::boolean ? "[0, 1]"
                                 : v.min && v.max && *v.max - *v.min < 20
                                     ? [&] {
                                         std::string list = "[";
                                         for (long k = std::lround(*v.min); k <= std::lround(*v.max); ++k) {
                                           list += (list.size() > 1 ? ", " : "") + std::to_string(k);
                                         }
                                         return list + "]";
                                       }()
                                     : "[0, 1]  # check: the values the agent chooses from";
      out << "discrete = { name = \"" << v.name << "\", values = " << values << " }\n";
    }
  }
  if (!continuous.empty()) {
    out << "continuous = [\n";
    for (const auto& line : continuous) out << line << "\n";
    out << "]\n";
  }
  if (continuous.empty() && !any_discrete) out << "# check: the FMU has no numeric inputs for the agent to set\n";
  bool any_parameter = false;
  for (const auto& v : d.variables) {
    if (v.causality != "parameter" || !v.numeric() || v.variability == "constant") continue;
    if (!any_parameter) out << "\n[parameters]  # fixed values, { uniform = [low, high] } per episode, or \"episode-seed\"\n";
    any_parameter = true;
    out << "# " << quoted(v.name) << " = " << v.start.value_or("0") << "\n";
  }
  // Inputs from outside the plant (weather, prices, occupancy) are boundary inputs, not
  // actions: the lines to write when some of the inputs above are (docs/FMU.md).
  out << "\n# Inputs the plant receives from outside (weather, prices, occupancy): move them from\n"
         "# [action] to a CSV (time, then one column per input) and uncomment; --algo mpc is\n"
         "# forecast the observed ones, and [planner] tells it the price and the comfort band.\n"
         "# [boundary]\n"
         "# file = \"boundary.csv\"\n"
         "# episode_start = \"drawn\"\n"
         "# forecast_error = { NAME = 1.0 }\n"
         "# [planner]\n"
         "# tariffs = [\"PRICE\"]\n"
         "# comfort = [ { name = \"T_ZONE\", low = 20.0, high = 23.0, price = 0.25 } ]\n";
  return out.str();
}

}  // namespace tcrl::fmu
