// Input values over time, read from a CSV file: a `time` column (in the FMU's time, going
// forward), then one column per input variable of the FMU, by name (numbers, or true and
// false). What tcrl-fmu --simulate --inputs drives an FMU with, and what a map's
// [boundary] sets every step (weather, prices, occupancy). A continuous Real input is
// interpolated linearly between the rows around a time; any other input holds the value of
// the last row at or before it (of rows with the same time, the last). Before the first row
// the first row's values hold, after the last row the last's.
#pragma once

#include <filesystem>
#include <vector>

#include "clients/fmu/model_description.h"

namespace tcrl::fmu {

struct InputSeries {
  std::vector<const ScalarVariable*> variables;  // the columns after time, in the file's order
  std::vector<double> times;
  std::vector<std::vector<double>> rows;  // rows[r][k]: variables[k] at times[r]

  double value(std::size_t k, double t) const;
};

// Throws std::runtime_error naming the file, the line and the fault: a missing time column,
// a column that names no input of the FMU (the near names listed), a cell that is not a
// number, a row of the wrong width, time going backwards, no rows. String inputs are
// skipped (they cannot be set).
InputSeries read_input_series(const std::filesystem::path& path, const ModelDescription& description);

}  // namespace tcrl::fmu
