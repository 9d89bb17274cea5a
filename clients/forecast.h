// A planning session's forecast from an env's: an env forecasts its exogenous signals to the
// episode's end (envs/environment.h), a plan reads at most its horizon's rows. Told when the
// episode ends (steps_left), the plan stops there and the forecast needs no more rows; not
// told, the last row is repeated to the horizon. An env's empty forecast (the episode's last
// step) stays empty, and the plan holds the present values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agents/settings.h"
#include "envs/environment.h"

namespace tcrl::clients {

// What a session of algo with settings reads: rows of width values (its exogenous
// observations), horizon of them; width 0 for one that reads no forecast, horizon 0 for one
// that does not plan.
struct ForecastShape {
  std::size_t width = 0;
  std::size_t horizon = 0;
};
// Throws agents::ConfigError as agents::describe_config does.
ForecastShape forecast_shape_of(const std::string& algo, const agents::Settings& settings);

// What a planning controller is told before it acts: the env's forecast (row-major, rows of
// EnvSpec::exogenous; empty: none), the actions the episode has left, the next one
// included (0: not known), and with --incumbent-candidate the incumbent's action on the
// observation it acts on.
struct Lookahead {
  std::vector<double> forecast;
  std::int64_t steps_left = 0;
  std::optional<envs::EnvAction> incumbent;
};

// rows: row-major, width values a row. Returns at most `horizon` rows: all of them, the
// last repeated, when steps_left is 0 (not known); else the rows a plan to the episode's end
// reads, min(horizon, steps_left) - 1 or more. None when rows is empty or width is 0.
std::vector<double> fitted_forecast(std::vector<double> rows, std::size_t width, std::size_t horizon,
                                    std::int64_t steps_left = 0);

}  // namespace tcrl::clients
