// tcrl-bench-plant-reference: a building plant's reference controllers on the same
// evaluation days a learned policy of each seed is evaluated on (envs/COOLING.md,
// envs/HEATING.md): the simple baseline, the tunable rule (envs/cooling_rule.h,
// envs/heating_rule.h), the oracle and the forecast MPC (bench/plants/*_oracle.h), and on
// the cooling plant the MPC with a model identified from the seed's training days
// (bench/plants/cooling_identification.h). One JSON line per seed
// with the days' mean return, energy, cost and comfort violation; --rules-from-stdin
// instead reads one rule (nine numbers) per line and answers each with the mean return
// over every seed and day, for a search (bench/plant_controllers.py).
#include <chrono>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "bench/plants/cooling_identification.h"
#include "bench/plants/cooling_oracle.h"
#include "bench/plants/heating_oracle.h"
#include "bench/seeds.h"
#include "envs/environment.h"
#include "envs/incumbent.h"

namespace {

using namespace tcrl;
using nlohmann::json;
using envs::Incumbent;

std::vector<double> numbers_of(const std::string& line) {
  std::vector<double> out;
  std::stringstream in(line);
  for (std::string part; std::getline(in, part, line.find(',') != std::string::npos ? ',' : ' ');) {
    if (part.empty()) continue;
    std::size_t used = 0;
    try {
      out.push_back(std::stod(part, &used));
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != part.size()) throw std::invalid_argument("a rule's parameter \"" + part + "\" is not a number");
  }
  return out;
}

// Means per day over a seed's evaluation days.
struct Totals {
  double ret = 0, energy_kwh = 0, cost = 0, violation_kh = 0, table_cost = 0;
  void add_day(double day_return, double energy, double cost_, double violation, int days) {
    ret += day_return / days;
    energy_kwh += energy / days;
    cost += cost_ / days;
    violation_kh += violation / days;
  }
};

// The first day of seed's evaluation, or the next one.
std::optional<std::uint64_t> day_seed(std::uint64_t seed, int day) {
  return day == 0 ? std::optional<std::uint64_t>(seed + envs::kEvalSeedOffset) : std::nullopt;
}

// The rule or the simple baseline (envs/incumbent.h) on a seed's evaluation days.
Totals run_controller(const Incumbent& controller, const std::string& variant, std::uint64_t seed, int days) {
  auto env = envs::make_environment(variant);
  Totals totals;
  for (int d = 0; d < days; ++d) {
    std::vector<double> obs = env->reset(day_seed(seed, d));
    double day_return = 0;
    for (bool done = false; !done;) {
      const auto r = env->step(controller(obs));
      day_return += r.reward;
      obs = r.obs;
      done = r.terminated || r.truncated;
    }
    const auto t = env->episode_totals();
    totals.add_day(day_return, t.at(0).second, t.at(1).second, t.at(2).second, days);
  }
  return totals;
}

template <class Plant, class Day>
Totals run_oracle(const std::function<Day(Plant&)>& oracle_day, std::uint64_t seed, int days) {
  Plant plant;
  Totals totals;
  for (int d = 0; d < days; ++d) {
    plant.reset(day_seed(seed, d));
    const Day day = oracle_day(plant);
    totals.add_day(-day.run_cost(), day.totals.energy_kwh, day.totals.cost, day.totals.violation_kh, days);
    totals.table_cost += day.table_cost / days;
  }
  return totals;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"A building plant's reference controllers (simple baseline, tunable rule, oracle) on the\n"
               "evaluation days of each seed, one JSON line per seed.",
               "tcrl-bench-plant-reference"};
  std::string plant = "cooling", controller = "baseline", seeds_text = "101-110", rule_text, variant;
  int days = 5;
  bool rules_from_stdin = false;
  double grid_step = 0.1;
  int action_levels = 11;
  app.add_option("--plant", plant, "cooling or heating")->check(CLI::IsMember({"cooling", "heating"}));
  int replan_every = 4;
  std::string forecast = "day-ahead";
  app.add_option("--controller", controller,
                 "baseline, rule, oracle (knows the day in advance), forecast-mpc (the exact model and "
                 "a forecast, replanning every --replan-every steps) or identified-mpc (cooling: the same MPC "
                 "with a grey-box model fitted to --identify-days of the seed's training days, acted by the "
                 "incumbent of --rule, else the simple baseline, with perturbations)")
      ->check(CLI::IsMember({"baseline", "rule", "oracle", "forecast-mpc", "identified-mpc"}));
  int identify_days = 14;
  bench::Perturbation perturbation;
  app.add_option("--identify-days", identify_days, "identified-mpc: days of identification data (default 14)")
      ->check(CLI::Range(1, 3650));
  app.add_option("--perturb-setpoint", perturbation.setpoint_probability,
                 "identified-mpc: probability a step's set-point is drawn at random (default 0.2)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--perturb-valve", perturbation.valve_noise,
                 "identified-mpc: largest uniform change to each valve, in [-1, 1] units (default 0.3)")
      ->check(CLI::Range(0.0, 2.0));
  app.add_option("--seeds", seeds_text, "seeds, as 101-110 or 1,2,5 (default 101-110)");
  app.add_option("--days", days, "evaluation days per seed (default 5)")->check(CLI::PositiveNumber);
  app.add_option("--variant", variant,
                 "the env variant the rule or baseline runs (default: the plant's whole, hybrid one)");
  app.add_option("--rule", rule_text, "the rule's nine parameters, comma-separated (envs/*_rule.h)");
  app.add_flag("--rules-from-stdin", rules_from_stdin,
               "read one rule per line; answer each with the mean return over every seed and day");
  app.add_option("--grid-step", grid_step, "oracle: K between zone-temperature grid points (default 0.1)")
      ->check(CLI::PositiveNumber);
  app.add_option("--action-levels", action_levels,
                 "oracle: openings per valve (cooling) or slab/fan-coil splits (heating), default 11")
      ->check(CLI::Range(2, 101));
  app.add_option("--forecast", forecast,
                 "forecast-mpc on the heat pump: day-ahead (a weather service's day mean and a pyranometer, the "
                 "default) or observed (only the outdoor temperature a learner observes, no sun)")
      ->check(CLI::IsMember({"day-ahead", "observed"}));
  app.add_option("--replan-every", replan_every, "forecast-mpc: steps between its plans (default 4, an hour)")
      ->check(CLI::Range(1, 96));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (variant.empty()) variant = plant;
    if (variant.rfind(plant, 0) != 0) throw std::invalid_argument("--variant " + variant + " is not a " + plant + " env");
    envs::make_environment(variant);  // an unknown variant is named here
    const auto seeds = bench::seeds_of(seeds_text);
    if (rules_from_stdin) {
      for (std::string line; std::getline(std::cin, line);) {
        const Incumbent c = envs::make_incumbent(variant, numbers_of(line));
        double total = 0;
        for (auto seed : seeds) total += run_controller(c, variant, seed, days).ret / static_cast<double>(seeds.size());
        std::cout << total << std::endl;
      }
      return 0;
    }
    const bool oracle = controller == "oracle", identified = controller == "identified-mpc";
    const bool plans = oracle || identified || controller == "forecast-mpc";
    if (identified && plant != "cooling") {
      throw std::invalid_argument("identified-mpc is built for the cooling plant only (the heat pump's grey-box model "
                                  "is not written yet)");
    }
    if (plans && variant != plant) throw std::invalid_argument("the " + controller + " runs the whole plant (" + plant + ")");
    if (forecast != "day-ahead" && (controller != "forecast-mpc" || plant != "heating")) {
      throw std::invalid_argument("--forecast is the heat pump's forecast-mpc's (the cooling plant's forecast already "
                                  "uses only what its observations show)");
    }
    const auto information =
        forecast == "observed" ? bench::HeatingForecast::kObserved : bench::HeatingForecast::kDayAhead;
    std::optional<std::vector<double>> rule;
    if (controller == "rule" && rule_text.empty()) throw std::invalid_argument("--controller rule needs --rule");
    if (!rule_text.empty() && (controller == "rule" || identified)) rule = numbers_of(rule_text);
    const Incumbent c = envs::make_incumbent(variant, rule);
    for (auto seed : seeds) {
      const auto start = std::chrono::steady_clock::now();
      Totals t;
      json identification;
      if (!plans) {
        t = run_controller(c, variant, seed, days);
      } else if (plant == "cooling") {
        bench::OracleGrid grid;
        grid.zone_step = grid_step;
        grid.valve_levels = action_levels;
        bench::SiteModel model;
        if (identified) {
          const bench::IdentificationDays data = bench::identification_days(c, seed, identify_days, perturbation);
          const auto fitted = std::make_shared<bench::IdentifiedCooling>(data.records);
          model = [fitted](int site, double zone, double load, double supply, double valve) {
            return fitted->site_step(site, zone, load, supply, valve);
          };
          identification = {{"days", identify_days}, {"return", data.mean_return},
                             {"violation_kh", data.violation_kh}, {"zone_rmse_k", fitted->zone_rmse()},
                             {"power_rmse_kw", fitted->power_rmse()},
                             {"perturb_setpoint", perturbation.setpoint_probability},
                             {"perturb_valve", perturbation.valve_noise}};
        }
        t = run_oracle<envs::CoolingPlant, bench::OracleDay>(
            [&](envs::CoolingPlant& p) {
              return oracle ? bench::oracle_day(p, grid)
                            : bench::forecast_mpc_day(p, grid, replan_every, envs::CoolingPlant::kStepsPerDay, model);
            },
            seed, days);
      } else {
        bench::HeatingOracleGrid grid;
        grid.zone_step = grid_step;
        grid.slab_step = 2.0 * grid_step;
        grid.split_levels = action_levels;
        t = run_oracle<envs::HeatingPlant, bench::HeatingOracleDay>(
            [&](envs::HeatingPlant& p) {
              return oracle ? bench::heating_oracle_day(p, grid)
                            : bench::heating_forecast_mpc_day(p, grid, replan_every,
                                                              envs::HeatingPlant::kStepsPerDay, information);
            },
            seed, days);
      }
      json line{{"plant", plant}, {"controller", controller}, {"variant", variant}, {"seed", seed}, {"days", days},
                {"return", t.ret}, {"energy_kwh", t.energy_kwh}, {"cost", t.cost}, {"violation_kh", t.violation_kh},
                {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
      if (plans) line["table_cost"] = t.table_cost;
      if (controller == "forecast-mpc" || identified) line["replan_every"] = replan_every;
      if (identified) line["identification"] = identification;
      if (controller == "forecast-mpc" && plant == "heating") line["forecast"] = forecast;
      std::cout << line.dump() << std::endl;
    }
  } catch (const std::exception& e) {
    std::cerr << "tcrl-bench-plant-reference: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
