// tcrl-bench-zone-oracle: the upper bound on the heat-pump zone FMU (envs/fmu/ZONE.md): on
// each evaluation day a run of seed S evaluates on (the same resets tcrl-fmu's evaluation
// makes), dynamic programming over the zone's two temperatures with the plant's exact
// equations (envs/fmu/zone_model.h) and the weather file's values as a perfect forecast,
// then the day run on the FMU itself by a one-step lookahead on that value function. What
// no controller that learns the plant and forecasts the weather can beat, up to the grid.
// Prints one JSON line: the days' returns and totals as tcrl-fmu reports them, and the
// largest difference between the equations' next state and the FMU's (a check that they are
// the FMU's equations).
#include <chrono>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "clients/fmu/fmu_environment.h"
#include "envs/environment.h"
#include "envs/fmu/zone_model.h"

namespace {

using namespace tcrl;
namespace zone = tcrl::envs::zone;

// The value grid: zone air 12-28 °C by 0.1 K, slab 12-34 °C by 0.25 K.
constexpr double kZoneLow = 12.0, kZoneStep = 0.1, kSlabLow = 12.0, kSlabStep = 0.25;
constexpr int kZonePoints = 161, kSlabPoints = 89;

struct ValueTable {
  std::vector<double> v = std::vector<double>(kZonePoints * kSlabPoints, 0.0);

  // Bilinear between grid points, clamped to the grid.
  double at(double zone_temp, double slab_temp) const {
    const double x = std::clamp((zone_temp - kZoneLow) / kZoneStep, 0.0, kZonePoints - 1.000001);
    const double y = std::clamp((slab_temp - kSlabLow) / kSlabStep, 0.0, kSlabPoints - 1.000001);
    const int i = static_cast<int>(x), j = static_cast<int>(y);
    const double a = x - i, b = y - j;
    auto g = [&](int p, int q) { return v[static_cast<std::size_t>(p * kSlabPoints + q)]; };
    return (1 - a) * ((1 - b) * g(i, j) + b * g(i, j + 1)) + a * ((1 - b) * g(i + 1, j) + b * g(i + 1, j + 1));
  }
};

int column_of(const fmu::InputSeries& series, const std::string& name) {
  for (std::size_t k = 0; k < series.variables.size(); ++k) {
    if (series.variables[k]->name == name) return static_cast<int>(k);
  }
  throw std::invalid_argument("the boundary file has no column " + name);
}

int observed(const fmu::FmuMap& map, const std::string& name) {
  for (std::size_t i = 0; i < map.observation.size(); ++i) {
    if (map.observation[i].variable->name == name) return static_cast<int>(i);
  }
  throw std::invalid_argument("the map does not observe " + name);
}

double reward_of(const zone::ZoneStep& step) { return -(step.cost + step.discomfort); }

}  // namespace

int main(int argc, char** argv) {
  std::string fmu_path, map_path;
  std::uint64_t seed = 1;
  int episodes = 10, levels = 21, choices = 101;
  CLI::App app{"The heat-pump zone FMU's upper bound: dynamic programming with the plant's exact equations and a\n"
               "perfect forecast on the evaluation days of --seed, the days then run on the FMU.",
               "tcrl-bench-zone-oracle"};
  app.add_option("--fmu", fmu_path, "build/fmu/zone_heat_pump.fmu")->required();
  app.add_option("--map", map_path, "envs/fmu/zone_heat_pump.toml")->required();
  app.add_option("--seed", seed, "the run's seed: its evaluation days")->capture_default_str();
  app.add_option("--eval-episodes", episodes, "evaluation days")->check(CLI::Range(1, 10000))->capture_default_str();
  app.add_option("--levels", levels, "modulation levels the dynamic programming tries")->check(CLI::Range(2, 1001))->capture_default_str();
  app.add_option("--choices", choices, "modulation levels the day's lookahead tries")->check(CLI::Range(2, 10001))->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    auto package = std::make_shared<fmu::FmuPackage>(fmu_path);
    auto map = std::make_shared<fmu::FmuMap>(fmu::read_fmu_map(map_path, package->description()));
    if (!map->boundary) throw std::invalid_argument(map_path + " has no [boundary]");
    const fmu::InputSeries& series = map->boundary->series;
    const int outdoor = column_of(series, "T_out"), solar = column_of(series, "solar"), price = column_of(series, "price"),
              occupied = column_of(series, "occupied");
    const int zone_obs = observed(*map, "T_zone"), slab_obs = observed(*map, "T_slab");
    fmu::FmuEnvironment env(package, map, "fmu-zone_heat_pump", nullptr);
    const int steps = map->episode_steps;
    const double h = map->step;
    std::vector<double> returns;
    nlohmann::json totals = nlohmann::json::object();
    double mismatch = 0;
    const auto started = std::chrono::steady_clock::now();
    for (int e = 0; e < episodes; ++e) {
      std::vector<double> obs = env.reset(e == 0 ? std::optional<std::uint64_t>(seed + envs::kEvalSeedOffset) : std::nullopt);
      const double t0 = env.time();
      std::vector<zone::ZoneInputs> inputs(static_cast<std::size_t>(steps));
      for (int k = 0; k < steps; ++k) {
        const double t = t0 + k * h;
        inputs[k] = {0.0, series.value(outdoor, t), series.value(solar, t), series.value(price, t), series.value(occupied, t)};
      }
      // Backwards over the day: the value of each grid state at each step.
      std::vector<ValueTable> value(static_cast<std::size_t>(steps) + 1);
      for (int k = steps - 1; k >= 0; --k) {
        for (int i = 0; i < kZonePoints; ++i) {
          for (int j = 0; j < kSlabPoints; ++j) {
            double best = -1e300;
            for (int l = 0; l < levels; ++l) {
              zone::ZoneInputs in = inputs[k];
              in.modulation = static_cast<double>(l) / (levels - 1);
              zone::ZoneState s{kZoneLow + i * kZoneStep, kSlabLow + j * kSlabStep};
              const double r = reward_of(zone::advance_zone(s, in, h));
              best = std::max(best, r + value[k + 1].at(s.zone, s.slab));
            }
            value[k].v[static_cast<std::size_t>(i * kSlabPoints + j)] = best;
          }
        }
      }
      // The day on the FMU: each step the modulation best by the equations and the next value.
      double total = 0;
      for (int k = 0; k < steps; ++k) {
        const zone::ZoneState now{obs[zone_obs], obs[slab_obs]};
        double best = -1e300, chosen = 0;
        zone::ZoneState predicted;
        for (int l = 0; l < choices; ++l) {
          zone::ZoneInputs in = inputs[k];
          in.modulation = static_cast<double>(l) / (choices - 1);
          zone::ZoneState s = now;
          const double q = reward_of(zone::advance_zone(s, in, h)) + value[k + 1].at(s.zone, s.slab);
          if (q > best) {
            best = q;
            chosen = in.modulation;
            predicted = s;
          }
        }
        const envs::EnvStep step = env.step({.discrete = -1, .continuous = {chosen}});
        mismatch = std::max({mismatch, std::abs(step.obs[zone_obs] - predicted.zone), std::abs(step.obs[slab_obs] - predicted.slab)});
        total += step.reward;
        obs = step.obs;
        if (step.terminated || step.truncated) break;
      }
      returns.push_back(total);
      for (const auto& [name, day_total] : env.episode_totals()) totals[name] = totals.value(name, 0.0) + day_total / episodes;
      std::cerr << "tcrl-bench-zone-oracle: seed " << seed << " day " << e + 1 << " of " << episodes << ": " << total << '\n';
    }
    double mean = 0;
    for (double r : returns) mean += r / static_cast<double>(returns.size());
    std::cout << nlohmann::json{{"seed", seed}, {"controller", "oracle"}, {"eval_mean_return", mean},
                                {"eval_returns", returns}, {"eval_totals", totals}, {"model_mismatch", mismatch},
                                {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()}}
                     .dump()
              << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "tcrl-bench-zone-oracle: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
