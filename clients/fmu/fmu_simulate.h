// tcrl-fmu --simulate: runs an FMU with no server, as fmusim does, so a model can be
// checked before anything learns on it. Inputs come from a CSV file (a time column, then
// one column per input variable by name; a continuous Real input is interpolated linearly
// between rows, any other input holds its row's value from that row's time on); every
// numeric output is written each communication step to a CSV file (time first; Booleans
// as 0 or 1). String outputs are skipped and named on the report. An FMU that ends the
// simulation itself (fmi2Discard with fmi2Terminated) stops it there, its last outputs written.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "clients/fmu/fmu_package.h"

namespace tcrl::fmu {

struct SimulationPlan {
  std::optional<std::filesystem::path> inputs;  // CSV of input values over time
  std::optional<double> stop_time;              // default: the FMU's DefaultExperiment stopTime
  std::optional<double> step;                   // default: its stepSize
  std::filesystem::path output;                 // CSV of the outputs
};

struct SimulationReport {
  int steps = 0;
  double stop_time = 0, step = 0;
  std::vector<std::string> columns;  // the output file's columns after time
  std::vector<std::string> skipped;  // outputs not written (String)
  bool ended_by_model = false;       // the FMU ended the simulation (fmi2Discard, terminated) at stop_time
};

// Throws std::runtime_error naming the file and the fault (a CSV row, an unknown input, a
// step the FMU refuses with its own messages).
SimulationReport simulate(FmuPackage& package, const SimulationPlan& plan, const FmuLogSink& sink);

}  // namespace tcrl::fmu
