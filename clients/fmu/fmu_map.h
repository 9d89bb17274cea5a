// The map file (TOML) that ties an FMU to a tcrl session, by FMU variable names: the
// observation (each variable with its physical range, which sets the session's
// obs_scaling=range), the action (one input chosen from a list of values, continuous
// inputs with their ranges, or both: a hybrid session), the reward formula, an optional
// end condition, the communication step, the episode length, parameters and start values
// (fixed, or drawn per episode from the run's seed) and the variables whose episode sums
// are reported, and the plant's incumbent controller. docs/FMU.md documents the format. read_fmu_map checks every name, causality,
// type and range against the FMU and throws MapError naming the file, the line and the fault.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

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
};

FmuMap read_fmu_map(const std::filesystem::path& path, const ModelDescription& description);
// The same from a map's text; where names it in messages.
FmuMap parse_fmu_map(const std::string& text, const std::string& where, const ModelDescription& description);

}  // namespace tcrl::fmu
