// The heat-pump office's upper bound: the best day a controller that knows the day's
// weather, gains and prices in advance can have. Dynamic programming backwards over the day
// on a grid of zone and slab temperatures (bilinear interpolation), with every compressor
// stage and a grid of slab/fan-coil splits; the day is then run on the real plant, each
// step's action chosen by one step of lookahead on the value table from the real state, as
// the cooling oracle does (bench/plants/cooling_oracle.h; envs/HEATING.md, "The oracle").
#pragma once

#include <vector>

#include "envs/heating.h"

namespace tcrl::bench {

struct HeatingOracleGrid {
  double zone_low = 12.0, zone_high = 28.0, zone_step = 0.1;  // °C
  double slab_low = 12.0, slab_high = 35.0, slab_step = 0.2;  // °C
  int split_levels = 11;                                      // from all fan coil to all slab
};

struct HeatingOracleDay {
  double table_cost = 0;  // the value table at the day's start (c)
  envs::HeatingPlant::StepCost totals;  // the day as run on the plant
  double run_cost() const { return totals.cost + envs::HeatingPlant::kComfortPrice * totals.violation_kh; }
};

// Runs one day on plant from its current state (just reset), knowing its inputs in advance
// (read from a copy of plant run through the day first).
HeatingOracleDay heating_oracle_day(envs::HeatingPlant& plant, const HeatingOracleGrid& grid);

// What the forecast MPC is told of the weather.
enum class HeatingForecast {
  // A weather service's: the day's mean outdoor temperature (day-ahead), the deviation from
  // it seen now decaying as the weather's does, and the solar peak once the sun is up (a
  // pyranometer), its mean before.
  kDayAhead,
  // Only what the plant's observations show a learner: the outdoor temperature now, whose
  // departure from the daily swing is taken to last the day, and no sun (its mean all day).
  kObserved,
};

// A causal reference: model-predictive control with the plant's exact model and a forecast
// instead of the day itself. Every replan_every steps it plans the rest of the day by the
// same dynamic programming on what it knows then (the schedule, the tariff and the weather
// as `information` says), and acts by one step of lookahead from the real state, for the
// first `steps` steps of the day. table_cost is its first plan's.
HeatingOracleDay heating_forecast_mpc_day(envs::HeatingPlant& plant, const HeatingOracleGrid& grid, int replan_every,
                                          int steps = envs::HeatingPlant::kStepsPerDay,
                                          HeatingForecast information = HeatingForecast::kDayAhead);

// The dynamic programming's open-loop plan over the given steps' inputs from a zone and slab
// temperature: each step's action by one step of lookahead on the value tables, the
// temperatures advanced by the plant's equations.
std::vector<envs::HeatingPlant::Action> heating_planned_actions(const std::vector<envs::HeatingPlant::Inputs>& inputs,
                                                                const HeatingOracleGrid& grid, double zone, double slab);

}  // namespace tcrl::bench
