#include "bench/plants/heating_oracle.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "bench/plants/value_table.h"

namespace tcrl::bench {
namespace {

using envs::HeatingPlant;
constexpr int kSteps = HeatingPlant::kStepsPerDay;

std::vector<HeatingPlant::Inputs> read_day(HeatingPlant plant) {  // a copy: the real one stays
  std::vector<HeatingPlant::Inputs> day;
  for (int t = 0; t < kSteps; ++t) {
    day.push_back(plant.inputs());
    plant.step({0.0, 0.0});
  }
  return day;
}

struct Choice {
  double value = std::numeric_limits<double>::infinity();
  HeatingPlant::Action action;
};

Choice best(const ValueTable& next, const HeatingPlant::Inputs& in, const HeatingOracleGrid& g, double zone,
            double slab) {
  Choice choice;
  for (int stage = 0; stage < HeatingPlant::kStages; ++stage) {
    // Off, the split changes nothing: one of them is enough.
    for (int k = 0; k < (stage == 0 ? 1 : g.split_levels); ++k) {
      const HeatingPlant::Action a{static_cast<double>(stage), -1.0 + 2.0 * k / (g.split_levels - 1)};
      const HeatingPlant::Transition t = HeatingPlant::advance(zone, slab, in, a);
      const double cost = t.electric_w / 1000.0 * HeatingPlant::kStepHours * in.price +
                          HeatingPlant::kComfortPrice * t.violation_k * HeatingPlant::kStepHours;
      const double value = cost + next.at(t.zone, t.slab);
      if (value < choice.value) choice = {value, a};
    }
  }
  return choice;
}

// tables[k]: the best cost from the k-th of the inputs' steps to the day's end (inputs[0]
// is the step planned from); the last table is 0.
std::vector<ValueTable> plan(const std::vector<HeatingPlant::Inputs>& inputs, const HeatingOracleGrid& grid) {
  const Axis zones{grid.zone_low, grid.zone_high, grid.zone_step}, slabs{grid.slab_low, grid.slab_high, grid.slab_step};
  std::vector<ValueTable> tables(inputs.size() + 1, ValueTable(zones, slabs));
  for (int k = static_cast<int>(inputs.size()) - 1; k >= 0; --k) {
    ValueTable& now = tables[k];
    for (int i = 0; i < zones.size(); ++i) {
      for (int j = 0; j < slabs.size(); ++j) now(i, j) = best(tables[k + 1], inputs[k], grid, zones.at(i), slabs.at(j)).value;
    }
  }
  return tables;
}

// What a forecast says at the plant's current step about the steps to the day's end: the
// schedule and the tariff, and the weather as `information` says (envs/HEATING.md, "The
// forecast MPC").
std::vector<HeatingPlant::Inputs> forecast(const HeatingPlant& plant, HeatingForecast information) {
  const HeatingPlant::State now = plant.state();
  const double hour = std::fmod(now[2], kSteps) * HeatingPlant::kStepHours;
  double day_mean = now[3], deviation = now[4], decay = HeatingPlant::kOutdoorNoiseDecay;
  double solar_peak = hour > HeatingPlant::kSunrise ? now[5] : HeatingPlant::kMaxSolarPeak / 2.0;
  if (information == HeatingForecast::kObserved) {
    HeatingPlant swing;  // the daily swing alone at this hour: a day of mean 0, no deviation
    swing.set_state({now[0], now[1], now[2], 0.0, 0.0, 0.0});
    day_mean = plant.inputs().outdoor - swing.inputs().outdoor;
    deviation = 0.0;
    decay = 1.0;
    solar_peak = HeatingPlant::kMaxSolarPeak / 2.0;
  }
  std::vector<HeatingPlant::Inputs> inputs;
  HeatingPlant ahead;
  for (int t = plant.elapsed_steps(); t < kSteps; ++t, deviation *= decay) {
    ahead.set_state({now[0], now[1], now[2] + (t - plant.elapsed_steps()), day_mean, deviation, solar_peak});
    inputs.push_back(ahead.inputs());
  }
  return inputs;
}

}  // namespace

HeatingOracleDay heating_oracle_day(HeatingPlant& plant, const HeatingOracleGrid& grid) {
  if (grid.split_levels < 2) throw std::invalid_argument("the oracle needs 2 or more split levels");
  const std::vector<HeatingPlant::Inputs> day = read_day(plant);
  const std::vector<ValueTable> tables = plan(day, grid);
  HeatingOracleDay out;
  out.table_cost = tables[0].at(plant.state()[0], plant.state()[1]);
  out.totals = run_day(plant, kSteps, [&](int t, const HeatingPlant::State& s) {
    return best(tables[t + 1], day[t], grid, s[0], s[1]).action;
  });
  return out;
}

HeatingOracleDay heating_forecast_mpc_day(HeatingPlant& plant, const HeatingOracleGrid& grid, int replan_every, int steps,
                                          HeatingForecast information) {
  if (grid.split_levels < 2) throw std::invalid_argument("the forecast MPC needs 2 or more split levels");
  std::vector<HeatingPlant::Inputs> inputs;
  std::vector<ValueTable> tables;
  HeatingOracleDay out;
  out.totals = run_day_replanning(
      plant, steps, kSteps, replan_every,
      [&](const HeatingPlant::State& s) {
        inputs = forecast(plant, information);
        tables = plan(inputs, grid);
        if (plant.elapsed_steps() == 0) out.table_cost = tables[0].at(s[0], s[1]);
      },
      [&](int k, const HeatingPlant::State& s) { return best(tables[k + 1], inputs[k], grid, s[0], s[1]).action; });
  return out;
}

std::vector<HeatingPlant::Action> heating_planned_actions(const std::vector<HeatingPlant::Inputs>& inputs,
                                                          const HeatingOracleGrid& grid, double zone, double slab) {
  if (grid.split_levels < 2) throw std::invalid_argument("the plan needs 2 or more split levels");
  const std::vector<ValueTable> tables = plan(inputs, grid);
  std::vector<HeatingPlant::Action> actions;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    actions.push_back(best(tables[k + 1], inputs[k], grid, zone, slab).action);
    const HeatingPlant::Transition t = HeatingPlant::advance(zone, slab, inputs[k], actions.back());
    zone = t.zone, slab = t.slab;
  }
  return actions;
}

}  // namespace tcrl::bench
