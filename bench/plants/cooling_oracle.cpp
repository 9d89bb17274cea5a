#include "bench/plants/cooling_oracle.h"

#include <limits>
#include <stdexcept>

#include "bench/plants/value_table.h"

namespace tcrl::bench {
namespace {

using envs::CoolingPlant;
constexpr int kSteps = CoolingPlant::kStepsPerDay;
constexpr int kSites = CoolingPlant::kSites;

// What the plant will see at each step of the day: loads and price.
struct DayInputs {
  std::vector<std::array<double, kSites>> load;
  std::vector<double> price;
};

DayInputs read_day(CoolingPlant plant) {  // a copy: the real one is left where it is
  DayInputs day;
  for (int t = 0; t < kSteps; ++t) {
    day.load.push_back({plant.load(0), plant.load(1)});
    day.price.push_back(plant.price());
    plant.step({2, {0.0, 0.0}});
  }
  return day;
}

double valve_action(const OracleGrid& g, int level) { return -1.0 + 2.0 * level / (g.valve_levels - 1); }

// One site's step and its cost (€ of electricity and of comfort) at step t.
struct SiteOutcome {
  Cell next;
  double cost;
};

// The plant's own equations, unless the planner has a model of its own.
CoolingPlant::SiteStep site_step(const SiteModel& model, int site, double zone, double load_kw, double supply,
                                 double valve) {
  return model ? model(site, zone, load_kw, supply, valve) : CoolingPlant::site_step(site, zone, load_kw, supply, valve);
}

SiteOutcome site_outcome(const SiteModel& model, const ValueTable& table, const DayInputs& day, int t, int site,
                         double zone, double supply, double valve) {
  const CoolingPlant::SiteStep s = site_step(model, site, zone, day.load[t][site], supply, valve);
  const double cost = (s.electric_kw * day.price[t] + CoolingPlant::kComfortPrice * s.violation_k) *
                      CoolingPlant::kStepHours;
  return {site == 0 ? table.x_cell(s.next_zone) : table.y_cell(s.next_zone), cost};
}

// The best action at step t from zone temperatures (z1, z2), given the table of step t + 1.
struct Choice {
  double value = std::numeric_limits<double>::infinity();
  CoolingPlant::Action action;
};

Choice best(const SiteModel& model, const ValueTable& next, const DayInputs& day, const OracleGrid& g, int t,
            double z1, double z2) {
  Choice choice;
  std::vector<SiteOutcome> first(g.valve_levels), second(g.valve_levels);
  for (int k = 0; k < CoolingPlant::kSetpoints; ++k) {
    const double supply = CoolingPlant::supply_temperature(k);
    for (int v = 0; v < g.valve_levels; ++v) {
      first[v] = site_outcome(model, next, day, t, 0, z1, supply, valve_action(g, v));
      second[v] = site_outcome(model, next, day, t, 1, z2, supply, valve_action(g, v));
    }
    for (int v1 = 0; v1 < g.valve_levels; ++v1) {
      for (int v2 = 0; v2 < g.valve_levels; ++v2) {
        const double value = first[v1].cost + second[v2].cost + next.at(first[v1].next, second[v2].next);
        if (value < choice.value) {
          choice.value = value;
          choice.action = {k, {valve_action(g, v1), valve_action(g, v2)}};
        }
      }
    }
  }
  return choice;
}

// tables[k]: the best cost from the k-th of day's steps to the day's end (day.load[0] and
// day.price[0] are the step planned from); the last table is 0.
std::vector<ValueTable> plan(const SiteModel& model, const DayInputs& day, const OracleGrid& grid) {
  const Axis zones{grid.zone_low, grid.zone_high, grid.zone_step};
  const int steps = static_cast<int>(day.price.size());
  std::vector<ValueTable> tables(steps + 1, ValueTable(zones, zones));
  for (int k = steps - 1; k >= 0; --k) {
    ValueTable& now = tables[k];
    for (int i = 0; i < zones.size(); ++i) {
      for (int j = 0; j < zones.size(); ++j) {
        now(i, j) = best(model, tables[k + 1], day, grid, k, zones.at(i), zones.at(j)).value;
      }
    }
  }
  return tables;
}

// What a forecast says at the plant's current step about the steps to the day's end: the
// loads' daily profile with the deviation seen now decaying as the load noise does, and
// the tariff (envs/COOLING.md, "The forecast MPC").
DayInputs forecast(const CoolingPlant& plant) {
  DayInputs day;
  for (const CoolingPlant::Obs& o : plant.expected_observations()) {
    day.load.push_back({o[2], o[3]});
    day.price.push_back(o[4]);
  }
  return day;
}

}  // namespace

OracleDay oracle_day(CoolingPlant& plant, const OracleGrid& grid) {
  const DayInputs day = read_day(plant);
  if (grid.valve_levels < 2) throw std::invalid_argument("the oracle needs 2 or more valve levels");
  const std::vector<ValueTable> tables = plan(nullptr, day, grid);
  OracleDay out;
  const auto start = plant.state();
  out.table_cost = tables[0].at(start[0], start[1]);
  out.totals = run_day(plant, kSteps, [&](int t, const CoolingPlant::State& s) {
    return best(nullptr, tables[t + 1], day, grid, t, s[0], s[1]).action;
  });
  return out;
}

OracleDay forecast_mpc_day(CoolingPlant& plant, const OracleGrid& grid, int replan_every, int steps,
                           const SiteModel& model) {
  if (grid.valve_levels < 2) throw std::invalid_argument("the forecast MPC needs 2 or more valve levels");
  DayInputs day;
  std::vector<ValueTable> tables;
  OracleDay out;
  out.totals = run_day_replanning(
      plant, steps, kSteps, replan_every,
      [&](const CoolingPlant::State& s) {
        day = forecast(plant);
        tables = plan(model, day, grid);
        if (plant.elapsed_steps() == 0) out.table_cost = tables[0].at(s[0], s[1]);
      },
      [&](int k, const CoolingPlant::State& s) {
        return best(model, tables[k + 1], day, grid, k, s[0], s[1]).action;
      });
  return out;
}

}  // namespace tcrl::bench
