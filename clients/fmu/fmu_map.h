// The map file (TOML) that ties an FMU to a tcrl session, by FMU variable names: the
// observation (each variable with its physical range, which sets the session's
// obs_scaling=range), the action (one input chosen from a list of values, continuous
// inputs with their ranges, or both: a hybrid session), the reward formula, an optional
// end condition, the communication step, the episode length, parameters and start values
// (fixed, or drawn per episode from the run's seed) and the variables whose episode sums
// are reported, the plant's incumbent controller, and boundary inputs (weather, prices,
// occupancy) set every step from a CSV file, whose observed ones a planning session is
// forecast. docs/FMU.md documents the format. read_fmu_map checks every name, causality,
// type and range against the FMU and throws MapError naming the file, the line and the fault.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "clients/fmu/input_series.h"
#include "clients/fmu/model_description.h"
#include "clients/fmu/signal_expression.h"

namespace tcrl::fmu {

class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RangedVariable {
  const ScalarVariable* variable = nullptr;
  double low = 0, high = 0;
};

struct DiscreteInput {
  const ScalarVariable* variable = nullptr;
  std::vector<double> values;  // action k sets the input to values[k]
};

// A value set before each episode's initialisation.
struct StartValue {
  enum class Kind { fixed, uniform, episode_seed };
  const ScalarVariable* variable = nullptr;
  Kind kind = Kind::fixed;
  double value = 0;          // fixed
  double low = 0, high = 0;  // uniform: drawn per episode
};

// The plant's incumbent controller as formulas over the FMU's variables (its own outputs,
// when the model holds its controller): for --baseline, --shadow and a guard rail's fallback.
struct IncumbentFormulas {
  std::optional<SignalExpression> discrete;  // the discrete input's value; the nearest listed value is chosen
  std::vector<SignalExpression> continuous;  // one per continuous input, clamped to its range
};

// [boundary]: inputs the plant receives from outside, set before every step from a CSV
// file (input_series.h), at the step's start time. The observed ones are the session's
// exogenous signals, and the env forecasts them from the same file.
struct Boundary {
  InputSeries series;
  // Each episode starts a whole number of episodes after start_time, drawn per episode
  // among those the file covers; otherwise every episode starts at start_time.
  bool drawn_start = false;
  int episodes_covered = 0;  // the whole episodes from start_time to the file's last time
  // Per column of series: the forecast's error, the standard deviation a day ahead of a
  // random walk over the lead time (0: the file's values exactly).
  std::vector<double> forecast_error;
};

// [planner]: what a planning session (mpc) is told of the plant, by observation index:
// the observed signals no action drives that are not boundary inputs (held at their present
// values over a plan), the prices an energy's cost scales with, and comfort bands it prices
// exactly (groups of the session settings tariffs, comfort_bands and scheduled_comfort_bands take).
struct PlannerHints {
  std::vector<int> exogenous;
  std::vector<double> tariffs;
  std::vector<double> comfort_bands;            // (observation, low, high, price) groups
  std::vector<double> scheduled_comfort_bands;  // (observation, schedule, low, high, low_off, high_off, price)
};

struct FmuMap {
  std::string where;  // the map file's path
  double start_time = 0;
  double step = 0;        // communication step, in the FMU's time unit (seconds)
  int episode_steps = 0;  // steps per episode; the episode then ends truncated
  std::vector<RangedVariable> observation;
  std::optional<DiscreteInput> discrete;
  std::vector<RangedVariable> continuous;
  SignalExpression reward;
  std::optional<SignalExpression> terminate;  // the episode ends terminated when nonzero
  std::vector<StartValue> start_values;
  std::vector<const ScalarVariable*> summed;  // [log] sum: reported per episode
  std::optional<double> solved_mean_return;   // --until-solved stops at this last-10 mean
  std::optional<IncumbentFormulas> incumbent;  // [incumbent]
  std::optional<Boundary> boundary;            // [boundary]
  PlannerHints planner;                        // [planner]
};

// The observation's components no action drives (ascending): the boundary inputs, each with
// the column of the boundary file that sets it, and [planner]'s exogenous ones, with none.
// What a planning session takes as exogenous, and what the env forecasts.
struct ExogenousObservation {
  int observation = 0;
  std::optional<std::size_t> column;  // none: held at its present value
};
std::vector<ExogenousObservation> exogenous_observations(const FmuMap& map);

FmuMap read_fmu_map(const std::filesystem::path& path, const ModelDescription& description);
// The same from a map's text; where names it in messages.
FmuMap parse_fmu_map(const std::string& text, const std::string& where, const ModelDescription& description);

}  // namespace tcrl::fmu
