// The cooling plant's upper bound: the best day a controller that knows the day's loads
// and prices in advance can have. Dynamic programming backwards over the day on a grid of
// both zone temperatures (bilinear interpolation between grid points), with every set-point
// and a grid of valve openings per site; the day is then run on the real plant, choosing
// each step's action by one step of lookahead on the value table from the real state.
// The day's run is an achievable cost (a bound from above on the optimum); the table's
// value at the start estimates the optimum, and its distance from the run says how fine
// the grid is (envs/COOLING.md, "The oracle").
#pragma once

#include <functional>
#include <vector>

#include "envs/cooling.h"

namespace tcrl::bench {

struct OracleGrid {
  double zone_low = 19.0, zone_high = 27.0;  // °C, both zones
  double zone_step = 0.1;                    // K between grid points
  int valve_levels = 11;                     // openings per site, from closed to fully open
};

struct OracleDay {
  double table_cost = 0;  // the value table at the day's start: the DP's estimate of the best day (€)
  envs::CoolingPlant::StepCost totals;  // the day as run on the plant
  double run_cost() const { return totals.cost + envs::CoolingPlant::kComfortPrice * totals.violation_kh; }
};

// Runs one day on plant from its current state (just reset), knowing its loads and prices
// in advance: a copy of plant is run first to read them (they do not depend on the actions).
OracleDay oracle_day(envs::CoolingPlant& plant, const OracleGrid& grid);

// A model of one site's step, in CoolingPlant::site_step's terms: what a planner believes.
using SiteModel = std::function<envs::CoolingPlant::SiteStep(int site, double zone, double load_kw, double supply,
                                                             double valve)>;

// A causal reference: model-predictive control with the plant's exact model and a forecast
// instead of the day itself. Every replan_every steps it plans the rest of the day by the
// same dynamic programming on what it knows then (the loads' daily profile, the deviation
// from it seen now decaying as the load noise does, the tariff), and acts by one step of
// lookahead from the real state, for the first `steps` steps of the day. table_cost is its
// first plan's. With a model, it plans with that model instead of the plant's equations
// (bench/plants/cooling_identification.h).
OracleDay forecast_mpc_day(envs::CoolingPlant& plant, const OracleGrid& grid, int replan_every,
                           int steps = envs::CoolingPlant::kStepsPerDay, const SiteModel& model = nullptr);

}  // namespace tcrl::bench
