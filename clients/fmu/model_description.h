// An FMU's modelDescription.xml as tcrl-fmu needs it: the FMI version, the co-simulation
// capabilities, the default experiment and the scalar variables (name, value reference,
// causality, variability, type, unit, start). parse_model_description refuses what
// tcrl-fmu cannot run, with messages that name the file: FMI 1.0 or 3.0, model exchange
// only, a malformed or incomplete description.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace tcrl::fmu {

enum class VariableType { real, integer, boolean, string, enumeration };

struct ScalarVariable {
  std::string name;
  unsigned int value_reference = 0;
  std::string causality = "local";       // parameter, calculatedParameter, input, output, local, independent
  std::string variability = "continuous";  // constant, fixed, tunable, discrete, continuous
  std::string initial;                   // exact, approx, calculated, or empty when not given
  VariableType type = VariableType::real;
  std::string unit;                      // the variable's own, or its declared type's
  std::optional<std::string> start;      // as the file writes it
  std::optional<double> min, max;        // the declared bounds of a Real or Integer
  std::string description;
  // A number tcrl-fmu can read and write: Real, Integer, Boolean or Enumeration.
  bool numeric() const { return type != VariableType::string; }
};

struct ModelDescription {
  std::string model_name;
  std::string guid;
  std::string model_identifier;  // the co-simulation binary's name
  bool can_get_and_set_state = false;
  bool can_handle_variable_step = false;
  std::optional<double> start_time, stop_time, step_size;  // DefaultExperiment
  std::vector<ScalarVariable> variables;

  // The variable of that name, or null.
  const ScalarVariable* find(const std::string& name) const;
  // Up to `count` variable names closest to name (edit distance), for "did you mean".
  std::vector<std::string> near_names(const std::string& name, std::size_t count = 3) const;
};

const char* type_name(VariableType type);

// Parses xml (the text of modelDescription.xml); where names the FMU in messages.
// Throws std::runtime_error.
ModelDescription parse_model_description(const std::string& xml, const std::string& where);

}  // namespace tcrl::fmu
