#include "clients/fmu/fmu_map.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "agents/settings.h"

namespace tcrl::fmu {
namespace {

// Reads one map: each fault names the file, the line and what is wrong.
class MapReader {
 public:
  MapReader(std::string where, const ModelDescription& description) : where_(std::move(where)), d_(description) {}

  [[noreturn]] void fail(const toml::node* node, const std::string& message) const {
    std::string at = where_;
    if (node != nullptr && node->source().begin.line > 0) at += ":" + std::to_string(node->source().begin.line);
    throw MapError(at + ": " + message);
  }

  void only_keys(const toml::table& table, const std::set<std::string>& known, const std::string& what) const {
    for (const auto& [key, node] : table) {
      if (known.count(std::string(key.str())) == 0) {
        std::vector<std::string> names(known.begin(), known.end());
        fail(&node, what + " has no key \"" + std::string(key.str()) + "\" (it takes " + agents::join(names, ", ") + ")");
      }
    }
  }

  double number(const toml::node& node, const std::string& what) const {
    const std::optional<double> value = node.value<double>();
    if (!value || (!node.is_floating_point() && !node.is_integer())) fail(&node, what + " must be a number");
    if (!std::isfinite(*value)) fail(&node, what + " must be finite");
    return *value;
  }

  std::vector<double> numbers(const toml::node& node, const std::string& what) const {
    const toml::array* array = node.as_array();
    if (array == nullptr) fail(&node, what + " must be a list of numbers");
    std::vector<double> values;
    for (const toml::node& element : *array) values.push_back(number(element, what));
    return values;
  }

  // A variable the map names, with the checks its role needs.
  const ScalarVariable& variable(const toml::node& node, const std::string& role) const {
    const std::optional<std::string> name = node.value<std::string>();
    if (!name || !node.is_string()) fail(&node, role + ": the variable's name must be a string");
    const ScalarVariable* v = d_.find(*name);
    if (v == nullptr) {
      fail(&node, role + ": the FMU has no variable \"" + *name + "\" (near: " + agents::join(d_.near_names(*name), ", ") +
                      "; tcrl-fmu --describe lists them all)");
    }
    if (!v->numeric()) fail(&node, role + ": " + *name + " is a String; tcrl-fmu exchanges numbers only");
    return *v;
  }

  void require_causality(const toml::node& node, const ScalarVariable& v, const std::set<std::string>& allowed,
                         const std::string& role) const {
    if (allowed.count(v.causality) == 0) {
      std::vector<std::string> names(allowed.begin(), allowed.end());
      fail(&node, role + ": " + v.name + " has causality " + v.causality + "; " + role + " takes " +
                      agents::join(names, " or ") + " variables");
    }
  }

  std::pair<double, double> range(const toml::table& entry, const std::string& role) const {
    const toml::node* node = entry.get("range");
    if (node == nullptr) fail(&entry, role + " needs range = [low, high]");
    const std::vector<double> values = numbers(*node, role + " range");
    if (values.size() != 2) {
      fail(node, role + " range has " + std::to_string(values.size()) + " values; it takes two, [low, high]");
    }
    if (!(values[0] < values[1])) fail(node, role + " range [" + std::to_string(values[0]) + ", " +
                                                 std::to_string(values[1]) + "] must have low < high");
    return {values[0], values[1]};
  }

  const toml::table& table_entry(const toml::node& node, const std::string& role) const {
    const toml::table* table = node.as_table();
    if (table == nullptr) fail(&node, role + " must be a table, as { name = \"...\", range = [low, high] }");
    return *table;
  }

  std::vector<RangedVariable> ranged_list(const toml::node& node, const std::set<std::string>& causalities,
                                          bool real_only, const std::string& role) const {
    const toml::array* array = node.as_array();
    if (array == nullptr || array->empty()) fail(&node, role + " must be a non-empty list of { name, range } tables");
    std::vector<RangedVariable> list;
    for (const toml::node& element : *array) {
      const toml::table& entry = table_entry(element, role);
      only_keys(entry, {"name", "range"}, role + " entry");
      const toml::node* name = entry.get("name");
      if (name == nullptr) fail(&entry, role + " entry needs a name");
      const ScalarVariable& v = variable(*name, role);
      require_causality(*name, v, causalities, role);
      if (real_only && v.type != VariableType::real) {
        fail(name, role + ": " + v.name + " is " + type_name(v.type) + "; a continuous action sets a Real input "
                                                                    "(a discrete input takes action.discrete)");
      }
      const auto [low, high] = range(entry, role + " " + v.name);
      list.push_back({&v, low, high});
    }
    return list;
  }

  DiscreteInput discrete(const toml::node& node) const {
    const toml::table& entry = table_entry(node, "action.discrete");
    only_keys(entry, {"name", "values"}, "action.discrete");
    const toml::node* name = entry.get("name");
    const toml::node* values = entry.get("values");
    if (name == nullptr || values == nullptr) fail(&entry, "action.discrete needs a name and values = [...]");
    const ScalarVariable& v = variable(*name, "action.discrete");
    require_causality(*name, v, {"input"}, "action.discrete");
    DiscreteInput input{&v, numbers(*values, "action.discrete values")};
    if (input.values.size() < 2) fail(values, "action.discrete values must list at least two choices");
    if (v.type != VariableType::real) {
      for (double x : input.values) {
        if (x != std::round(x)) fail(values, v.name + " is " + type_name(v.type) + ", so its values must be whole numbers");
      }
    }
    return input;
  }

  std::vector<StartValue> start_values(const toml::table& table) const {
    std::vector<StartValue> values;
    for (const auto& [key, node] : table) {
      const std::string name(key.str());
      const ScalarVariable* v = d_.find(name);
      if (v == nullptr) {
        fail(&node, "parameters: the FMU has no variable \"" + name + "\" (near: " + agents::join(d_.near_names(name), ", ") + ")");
      }
      if (!v->numeric()) fail(&node, "parameters: " + name + " is a String; tcrl-fmu sets numbers only");
      const bool settable = v->variability != "constant" &&
                            (v->causality == "parameter" || v->causality == "input" ||
                             v->initial == "exact" || v->initial == "approx");
      if (!settable) {
        fail(&node, "parameters: " + name + " (causality " + v->causality + ", variability " + v->variability +
                        ") cannot be set before initialisation; set parameters, inputs or variables with a start value");
      }
      StartValue value;
      value.variable = v;
      if (node.is_string()) {
        if (node.value<std::string>() != "episode-seed") {
          fail(&node, "parameters: " + name + " = \"" + *node.value<std::string>() +
                          "\": a string value must be \"episode-seed\" (the episode's seed)");
        }
        if (v->type != VariableType::integer) fail(&node, "parameters: episode-seed goes to an Integer, and " + name + " is " + type_name(v->type));
        value.kind = StartValue::Kind::episode_seed;
      } else if (const toml::table* drawn = node.as_table()) {
        only_keys(*drawn, {"uniform"}, "parameters." + name);
        const toml::node* uniform = drawn->get("uniform");
        if (uniform == nullptr) fail(&node, "parameters." + name + " needs uniform = [low, high]");
        const std::vector<double> bounds = numbers(*uniform, "parameters." + name + " uniform");
        if (bounds.size() != 2 || !(bounds[0] <= bounds[1])) {
          fail(uniform, "parameters." + name + " uniform takes two numbers [low, high] with low <= high");
        }
        value.kind = StartValue::Kind::uniform;
        value.low = bounds[0];
        value.high = bounds[1];
      } else if (node.is_boolean()) {
        value.value = *node.value<bool>() ? 1.0 : 0.0;
      } else {
        value.value = number(node, "parameters." + name);
      }
      values.push_back(value);
    }
    return values;
  }

  FmuMap read(const toml::table& root) const {
    only_keys(root, {"step", "episode_steps", "start_time", "reward", "terminate", "observation", "action",
                     "parameters", "log", "solved_mean_return", "incumbent", "boundary",
                     "planner"},
              "the map");
    const double start_time = root.get("start_time") ? number(*root.get("start_time"), "start_time")
                                                     : d_.start_time.value_or(0.0);
    double step = 0;
    if (const toml::node* node = root.get("step")) {
      step = number(*node, "step");
      if (!(step > 0)) fail(node, "step must be positive (the communication step, in seconds)");
    } else if (d_.step_size && *d_.step_size > 0) {
      step = *d_.step_size;
    } else {
      fail(nullptr, "no step: the FMU's DefaultExperiment gives no stepSize, so the map must (step = seconds)");
    }
    int episode_steps = 0;
    if (const toml::node* node = root.get("episode_steps")) {
      const std::optional<std::int64_t> n = node->value<std::int64_t>();
      if (!n || !node->is_integer() || *n < 1 || *n > 100'000'000) fail(node, "episode_steps must be a whole number >= 1");
      episode_steps = static_cast<int>(*n);
    } else if (d_.stop_time && *d_.stop_time > start_time) {
      episode_steps = std::max(1, static_cast<int>(std::lround((*d_.stop_time - start_time) / step)));
    } else {
      fail(nullptr, "no episode_steps: the FMU's DefaultExperiment gives no stopTime, so the map must");
    }

    const toml::node* observation = root.get("observation");
    if (observation == nullptr) fail(nullptr, "no observation: list the variables the agent sees, with their ranges");
    auto observed = ranged_list(*observation, {"output", "input", "local", "calculatedParameter"}, false, "observation");

    const toml::node* action_node = root.get("action");
    if (action_node == nullptr || !action_node->is_table()) {
      fail(action_node, "no [action] table: give action.discrete, action.continuous or both");
    }
    const toml::table& action = *action_node->as_table();
    only_keys(action, {"discrete", "continuous"}, "[action]");
    std::optional<DiscreteInput> chosen;
    if (const toml::node* node = action.get("discrete")) chosen = discrete(*node);
    std::vector<RangedVariable> continuous;
    if (const toml::node* node = action.get("continuous")) continuous = ranged_list(*node, {"input"}, true, "action.continuous");
    if (!chosen && continuous.empty()) fail(action_node, "[action] needs discrete, continuous or both");

    const toml::node* reward_node = root.get("reward");
    if (reward_node == nullptr || !reward_node->is_string()) {
      fail(reward_node, "reward must be a string: an output's name or a formula over the FMU's variables");
    }
    SignalExpression reward = expression(*reward_node, "reward");
    std::optional<SignalExpression> terminate;
    if (const toml::node* node = root.get("terminate")) {
      if (!node->is_string()) fail(node, "terminate must be a string: a condition such as \"T_zone > 40\"");
      terminate = expression(*node, "terminate");
    }
    std::vector<StartValue> starts;
    if (const toml::node* node = root.get("parameters")) {
      if (!node->is_table()) fail(node, "parameters must be a table: name = value, { uniform = [low, high] } or \"episode-seed\"");
      starts = start_values(*node->as_table());
    }
    std::vector<const ScalarVariable*> summed;
    if (const toml::node* node = root.get("log")) {
      if (!node->is_table()) fail(node, "log must be a table: sum = [names]");
      only_keys(*node->as_table(), {"sum"}, "[log]");
      if (const toml::node* sum = node->as_table()->get("sum")) {
        const toml::array* names = sum->as_array();
        if (names == nullptr) fail(sum, "log.sum must be a list of variable names");
        for (const toml::node& name : *names) summed.push_back(&variable(name, "log.sum"));
      }
    }
    std::optional<double> solved;
    if (const toml::node* node = root.get("solved_mean_return")) solved = number(*node, "solved_mean_return");
    std::optional<IncumbentFormulas> incumbent;
    if (const toml::node* node = root.get("incumbent")) incumbent = incumbent_formulas(*node, chosen.has_value(), continuous.size());
    std::optional<Boundary> boundary;
    if (const toml::node* node = root.get("boundary")) {
      boundary = boundary_inputs(*node, chosen, continuous, start_time, step * episode_steps);
    }
    PlannerHints planner;
    if (const toml::node* node = root.get("planner")) planner = planner_hints(*node, observed);
    return FmuMap{where_, start_time, step, episode_steps, std::move(observed), std::move(chosen),
                  std::move(continuous), std::move(reward), std::move(terminate), std::move(starts), std::move(summed),
                  solved, std::move(incumbent), std::move(boundary), std::move(planner)};
  }

  // The observation index of a name the map observes.
  double observed_index(const toml::node& node, const std::vector<RangedVariable>& observed, const std::string& role) const {
    const std::optional<std::string> name = node.value<std::string>();
    if (!name || !node.is_string()) fail(&node, role + " must name an observed variable (a string)");
    for (std::size_t i = 0; i < observed.size(); ++i) {
      if (observed[i].variable->name == *name) return static_cast<double>(i);
    }
    std::vector<std::string> names;
    for (const auto& o : observed) names.push_back(o.variable->name);
    fail(&node, role + ": " + *name + " is not in the observation (it has " + agents::join(names, ", ") + ")");
  }

  PlannerHints planner_hints(const toml::node& node, const std::vector<RangedVariable>& observed) const {
    const toml::table* table = node.as_table();
    if (table == nullptr) fail(&node, "[planner] must be a table: exogenous = [names], tariffs = [names], comfort = [bands]");
    only_keys(*table, {"exogenous", "tariffs", "comfort"}, "[planner]");
    PlannerHints hints;
    if (const toml::node* exogenous = table->get("exogenous")) {
      const toml::array* names = exogenous->as_array();
      if (names == nullptr) fail(exogenous, "planner.exogenous must be a list of observed names (signals no action drives)");
      for (const toml::node& name : *names) {
        hints.exogenous.push_back(static_cast<int>(observed_index(name, observed, "planner.exogenous")));
      }
    }
    if (const toml::node* tariffs = table->get("tariffs")) {
      const toml::array* names = tariffs->as_array();
      if (names == nullptr) fail(tariffs, "planner.tariffs must be a list of observed names (prices)");
      for (const toml::node& name : *names) hints.tariffs.push_back(observed_index(name, observed, "planner.tariffs"));
    }
    const toml::node* comfort = table->get("comfort");
    if (comfort == nullptr) return hints;
    const toml::array* bands = comfort->as_array();
    if (bands == nullptr) fail(comfort, "planner.comfort must be a list of { name, low, high, price } tables");
    for (const toml::node& element : *bands) {
      const toml::table* band = element.as_table();
      if (band == nullptr) fail(&element, "planner.comfort holds tables: { name, low, high, price }, with schedule, "
                                          "low_off and high_off for a band that follows a schedule");
      const bool scheduled = band->get("schedule") != nullptr;
      only_keys(*band, scheduled ? std::set<std::string>{"name", "schedule", "low", "high", "low_off", "high_off", "price"}
                                 : std::set<std::string>{"name", "low", "high", "price", "schedule"},
                "a planner.comfort band");
      auto required = [&](const char* key) -> const toml::node& {
        const toml::node* value = band->get(key);
        if (value == nullptr) fail(&element, std::string("a planner.comfort band needs ") + key);
        return *value;
      };
      const double index = observed_index(required("name"), observed, "planner.comfort name");
      const double low = number(required("low"), "planner.comfort low"), high = number(required("high"), "planner.comfort high");
      const double price = number(required("price"), "planner.comfort price");
      if (!(low < high)) fail(&element, "a planner.comfort band needs low < high");
      if (price < 0) fail(&element, "a planner.comfort band's price (per kelvin and step) must be >= 0");
      if (!scheduled) {
        hints.comfort_bands.insert(hints.comfort_bands.end(), {index, low, high, price});
        continue;
      }
      const double schedule = observed_index(required("schedule"), observed, "planner.comfort schedule");
      const double low_off = number(required("low_off"), "planner.comfort low_off");
      const double high_off = number(required("high_off"), "planner.comfort high_off");
      if (!(low_off < high_off)) fail(&element, "a planner.comfort band needs low_off < high_off");
      hints.scheduled_comfort_bands.insert(hints.scheduled_comfort_bands.end(),
                                           {index, schedule, low, high, low_off, high_off, price});
    }
    return hints;
  }

  Boundary boundary_inputs(const toml::node& node, const std::optional<DiscreteInput>& chosen,
                           const std::vector<RangedVariable>& continuous, double start_time, double episode_length) const {
    const toml::table* table = node.as_table();
    if (table == nullptr) fail(&node, "[boundary] must be a table: file = \"inputs.csv\", episode_start, forecast_error");
    only_keys(*table, {"file", "episode_start", "forecast_error"}, "[boundary]");
    const toml::node* file = table->get("file");
    if (file == nullptr || !file->is_string()) {
      fail(file ? file : &node, "boundary.file must name a CSV file: a time column, then one column per FMU input");
    }
    std::filesystem::path path = *file->value<std::string>();
    if (path.is_relative()) path = std::filesystem::path(where_).parent_path() / path;
    Boundary boundary;
    try {
      boundary.series = read_input_series(path, d_);
    } catch (const std::runtime_error& e) {
      fail(file, std::string("boundary.file: ") + e.what());
    }
    for (const ScalarVariable* v : boundary.series.variables) {
      const bool acted = (chosen && chosen->variable == v) ||
                         std::any_of(continuous.begin(), continuous.end(), [&](const RangedVariable& c) { return c.variable == v; });
      if (acted) fail(file, "boundary.file sets " + v->name + ", which the action sets: a boundary input comes from outside");
    }
    if (const toml::node* start = table->get("episode_start")) {
      const std::optional<std::string> how = start->value<std::string>();
      if (!how || (*how != "fixed" && *how != "drawn")) {
        fail(start, "boundary.episode_start must be \"fixed\" (every episode at start_time) or \"drawn\" (each "
                    "episode a whole number of episodes later, drawn within the file)");
      }
      boundary.drawn_start = *how == "drawn";
    }
    const double covered = (boundary.series.times.back() - start_time) / episode_length;
    boundary.episodes_covered = covered > -1e-9 ? static_cast<int>(std::floor(covered + 1e-9)) : 0;
    if (boundary.drawn_start && boundary.episodes_covered < 1) {
      fail(table->get("episode_start"), "boundary.episode_start = \"drawn\" needs the file to cover an episode: it "
                                        "ends at time " + std::to_string(boundary.series.times.back()) +
                                        ", before start_time + step * episode_steps = " +
                                        std::to_string(start_time + episode_length));
    }
    boundary.forecast_error.assign(boundary.series.variables.size(), 0.0);
    if (const toml::node* errors = table->get("forecast_error")) {
      if (!errors->is_table()) fail(errors, "boundary.forecast_error must be a table: NAME = error a day ahead");
      for (const auto& [key, value] : *errors->as_table()) {
        const std::string name(key.str());
        const auto& columns = boundary.series.variables;
        const auto at = std::find_if(columns.begin(), columns.end(), [&](const ScalarVariable* v) { return v->name == name; });
        if (at == columns.end()) fail(&value, "boundary.forecast_error: " + name + " is not a column of boundary.file");
        const double error = number(value, "boundary.forecast_error." + name);
        if (error < 0) fail(&value, "boundary.forecast_error." + name + " must be >= 0 (a standard deviation)");
        boundary.forecast_error[static_cast<std::size_t>(at - columns.begin())] = error;
      }
    }
    return boundary;
  }

  IncumbentFormulas incumbent_formulas(const toml::node& node, bool discrete, std::size_t continuous) const {
    const toml::table* table = node.as_table();
    if (table == nullptr) fail(&node, "[incumbent] must be a table: discrete = \"formula\", continuous = [\"formula\", ...]");
    only_keys(*table, {"discrete", "continuous"}, "[incumbent]");
    IncumbentFormulas formulas;
    const toml::node* k = table->get("discrete");
    if (discrete != (k != nullptr)) {
      fail(&node, discrete ? "[incumbent] needs discrete: the action has a discrete input"
                           : "[incumbent] has discrete, and the action has no discrete input");
    }
    if (k != nullptr) {
      if (!k->is_string()) fail(k, "incumbent.discrete must be a formula (a string)");
      formulas.discrete = expression(*k, "incumbent.discrete");
    }
    const toml::node* c = table->get("continuous");
    const toml::array* list = c ? c->as_array() : nullptr;
    if ((c != nullptr && list == nullptr) || (list ? list->size() : 0) != continuous) {
      fail(c ? c : &node, "incumbent.continuous must list " + std::to_string(continuous) +
                              " formulas, one per action.continuous input");
    }
    if (list != nullptr) {
      for (const toml::node& f : *list) {
        if (!f.is_string()) fail(&f, "incumbent.continuous holds formulas (strings)");
        formulas.continuous.push_back(expression(f, "incumbent.continuous"));
      }
    }
    return formulas;
  }

 private:
  SignalExpression expression(const toml::node& node, const std::string& what) const {
    try {
      return SignalExpression(*node.value<std::string>(), what, d_);
    } catch (const std::invalid_argument& e) {
      fail(&node, e.what());
    }
  }

  std::string where_;
  const ModelDescription& d_;
};

}  // namespace

std::vector<ExogenousObservation> exogenous_observations(const FmuMap& map) {
  std::vector<ExogenousObservation> found;
  const std::vector<const ScalarVariable*> none;
  const auto& columns = map.boundary ? map.boundary->series.variables : none;
  const auto& held = map.planner.exogenous;
  for (std::size_t i = 0; i < map.observation.size(); ++i) {
    const auto at = std::find(columns.begin(), columns.end(), map.observation[i].variable);
    if (at != columns.end()) {
      found.push_back({static_cast<int>(i), static_cast<std::size_t>(at - columns.begin())});
    } else if (std::find(held.begin(), held.end(), static_cast<int>(i)) != held.end()) {
      found.push_back({static_cast<int>(i), std::nullopt});
    }
  }
  return found;
}

FmuMap parse_fmu_map(const std::string& text, const std::string& where, const ModelDescription& description) {
  toml::table root;
  try {
    root = toml::parse(text, where);
  } catch (const toml::parse_error& e) {
    throw MapError(where + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " + std::string(e.description()));
  }
  return MapReader(where, description).read(root);
}

FmuMap read_fmu_map(const std::filesystem::path& path, const ModelDescription& description) {
  std::ifstream in(path);
  if (!in) throw MapError(path.string() + ": cannot read the map file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_fmu_map(text.str(), path.string(), description);
}

}  // namespace tcrl::fmu
