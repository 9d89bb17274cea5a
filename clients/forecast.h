// A planning session's forecast from an env's: an env forecasts its exogenous signals to the
// episode's end (envs/environment.h), a plan reads exactly its horizon's rows. Near the end,
// the last row is repeated; an env's empty forecast (the episode's last step) stays empty,
// and the plan holds the present values.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "agents/settings.h"

namespace tcrl::clients {

// What a session of algo with settings reads: rows of width values (its exogenous
// observations), horizon of them; width 0 for one that reads no forecast.
struct ForecastShape {
  std::size_t width = 0;
  std::size_t horizon = 0;
};
// Throws agents::ConfigError as agents::describe_config does.
ForecastShape forecast_shape_of(const std::string& algo, const agents::Settings& settings);

// rows: row-major, width values a row. Returns `horizon` rows (none when rows is empty or
// width is 0).
std::vector<double> fitted_forecast(std::vector<double> rows, std::size_t width, std::size_t horizon);

}  // namespace tcrl::clients
