// tcrl-bench-heating-planner: the search's own limit on the heat pump (envs/HEATING.md). On
// each seed's evaluation days the server's CEM planner (agents/planner.h), with the mpc
// preset's settings, plans at every step with the plant's own equations instead of a learned
// model, and the forecast the env sends a session (HeatingPlant::expected_observations). The
// sun is not an observation: the equations take its mean profile (a 1 kW peak), or with
// --known-sun the day's own. The comfort part is priced as the session's known reward is
// (the occupancy's band at the step's start, narrowed by --comfort-margin). If this loses to
// the tuned thermostat, the search is what loses, not the learned model. --value-states turns
// on the fitted-value plan (agents/value_sequence.h); --dp-candidate N hands the planner, every
// N steps, the plan of the oracle's dynamic programming on the same forecast (priced without
// the margin, bench/plants/heating_oracle.h) as a candidate: what a better search would give.
// One JSON line per seed: the days' mean return and comfort violation, and the planning time
// per decision.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "agents/planner.h"
#include "bench/median.h"
#include "bench/plants/heating_oracle.h"
#include "bench/seeds.h"
#include "envs/environment.h"
#include "envs/heating.h"

namespace {

using namespace tcrl;
using envs::HeatingPlant;

const std::vector<int> kExogenous(HeatingPlant::kExogenous.begin(), HeatingPlant::kExogenous.end());

// What the weather, the people and the tariff do at an observation (a row of kObsDim
// values): the hour from its sine and cosine, the outdoor temperature, price and occupancy as
// the forecast wrote them, the sun at solar_peak's profile.
HeatingPlant::Inputs inputs_of(const Eigen::Ref<const Eigen::RowVectorXd>& obs, double solar_peak) {
  double hour = std::atan2(obs(6), obs(7)) * 24.0 / (2.0 * std::numbers::pi);
  if (hour < 0) hour += 24.0;
  HeatingPlant::Inputs in;
  in.outdoor = obs(2);
  in.price = obs(5);
  in.occupied = obs(8) > 0.5;
  in.internal_w = in.occupied ? 1500.0 : 200.0;
  in.solar_w = hour >= HeatingPlant::kSunrise && hour <= HeatingPlant::kSunset
                   ? solar_peak * std::max(0.0, std::sin(std::numbers::pi * (hour - HeatingPlant::kSunrise) /
                                                          (HeatingPlant::kSunset - HeatingPlant::kSunrise)))
                   : 0.0;
  return in;
}

// The heat pump's equations on the rolled-out observations (their inputs as inputs_of reads
// them), energy cost only.
class ExactHeatingModel final : public agents::PlanningModel {
 public:
  explicit ExactHeatingModel(double solar_peak) : solar_peak_(solar_peak) {}
  int obs_dim() const override { return HeatingPlant::kObsDim; }
  void predict_batch(const Eigen::MatrixXd& obs, const std::vector<agents::Action>& actions, Eigen::MatrixXd& next,
                     Eigen::VectorXd& reward) const override {
    next = obs;
    reward.resize(obs.rows());
    for (Eigen::Index r = 0; r < obs.rows(); ++r) {
      const HeatingPlant::Inputs in = inputs_of(obs.row(r), solar_peak_);
      const agents::Action& a = actions[static_cast<std::size_t>(r)];
      const auto t = HeatingPlant::advance(obs(r, 0), obs(r, 1), in, {double(a.discrete), a.continuous.at(0)});
      next(r, 0) = t.zone;
      next(r, 1) = t.slab;
      next(r, 3) = t.electric_w;
      next(r, 4) = obs(r, 4) + t.electric_w * HeatingPlant::kStepHours;
      reward(r) = -t.electric_w * HeatingPlant::kStepHours / 1000.0 * in.price;
    }
  }
  void set_solar_peak(double peak) { solar_peak_ = peak; }
  double solar_peak() const { return solar_peak_; }

 private:
  double solar_peak_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The CEM planner with the heat pump's own equations and its forecast, on each seed's evaluation\n"
               "days: how well the search does when the model is perfect. One JSON line per seed.",
               "tcrl-bench-heating-planner"};
  std::string seeds_text = "1-3";
  app.add_option("--seeds", seeds_text, "seeds, as 1-3 or 1,2,5 (default 1-3)");
  int eval_days = 5;
  app.add_option("--days", eval_days, "evaluation days per seed (default 5)")->check(CLI::PositiveNumber);
  agents::PlannerSettings planner;  // the building-15min preset's
  planner.horizon = HeatingPlant::kStepsPerDay;
  planner.samples = 256;
  planner.elites = 24;
  planner.iterations = 4;
  planner.block = 4;
  planner.refine_sweeps = 6;
  app.add_option("--iterations", planner.iterations, "CEM iterations (default 4)")->check(CLI::Range(1, 100));
  app.add_option("--refine-sweeps", planner.refine_sweeps, "refining sweeps (default 6)")->check(CLI::Range(0, 100));
  app.add_option("--block", planner.block, "steps a sampled action is held (default 4)")->check(CLI::Range(1, 96));
  app.add_option("--samples", planner.samples, "sequences per iteration (default 256)")->check(CLI::Range(2, 100000));
  app.add_option("--elites", planner.elites, "elites per refit (default 24)")->check(CLI::Range(1, 100000));
  app.add_option("--value-states", planner.value_states, "states of the value plan's fit (default 0: none)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--value-levels", planner.value_levels, "the value plan's levels per continuous value (default 3)")
      ->check(CLI::Range(2, 50));
  double margin = 0.1;
  app.add_option("--comfort-margin", margin, "K each band is narrowed by while planning (default 0.1)")
      ->check(CLI::Range(0.0, 2.0));
  int dp_every = 0;
  app.add_option("--dp-candidate", dp_every,
                 "every this many steps, the plan of the oracle's dynamic programming on the same forecast is a "
                 "candidate: what a better search would give (default 0: none)")
      ->check(CLI::NonNegativeNumber);
  bench::HeatingOracleGrid dp_grid;
  // Twice as coarse as the oracle's (about 1 % off the optimum, envs/HEATING.md), at a quarter of its time.
  dp_grid.zone_step = 0.2, dp_grid.slab_step = 0.4;
  bool known_sun = false;
  app.add_flag("--known-sun", known_sun, "the equations take the day's own solar peak instead of the mean");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const agents::ActionSpace space{HeatingPlant::kStages, {-1.0f}, {1.0f}};
  auto known_reward = [margin](const Eigen::MatrixXd& start, const Eigen::MatrixXd& next, Eigen::VectorXd& reward) {
    for (Eigen::Index i = 0; i < next.rows(); ++i) {
      const auto band = HeatingPlant::comfort_band(start(i, 8) > 0.5);
      const double low = band[0] + margin, high = band[1] - margin, zone = next(i, 0);
      reward(i) -= HeatingPlant::kComfortPrice * HeatingPlant::kStepHours * std::max({0.0, low - zone, zone - high});
    }
  };
  std::vector<std::uint64_t> seeds;
  try {
    seeds = bench::seeds_of(seeds_text);
  } catch (const std::exception& e) {  // a bad list, or a seed beyond 64 bits
    std::cerr << "tcrl-bench-heating-planner: " << e.what() << '\n';
    return 2;
  }
  try {
    agents::CemPlanner check(space, planner, 0);
  } catch (const std::invalid_argument& e) {  // elites or value states beyond the samples
    std::cerr << "tcrl-bench-heating-planner: " << e.what() << '\n';
    return 2;
  }
  for (const std::uint64_t seed : seeds) {
    agents::CemPlanner cem(space, planner, seed);
    ExactHeatingModel model(HeatingPlant::kMaxSolarPeak / 2.0);
    HeatingPlant plant;
    double day_return = 0, violation = 0;
    std::vector<double> plan_ms;
    for (int d = 0; d < eval_days; ++d) {
      HeatingPlant::Obs obs = d == 0 ? plant.reset(seed + envs::kEvalSeedOffset) : plant.reset();
      if (known_sun) model.set_solar_peak(plant.state()[5]);
      std::vector<agents::Action> last_plan;
      for (int t = 0; t < HeatingPlant::kStepsPerDay; ++t) {
        const auto began = std::chrono::steady_clock::now();
        const std::vector<HeatingPlant::Obs> ahead = plant.expected_observations();
        std::vector<std::vector<float>> forecast;
        for (std::size_t k = 1; k < ahead.size(); ++k) {
          std::vector<float> row;
          for (int c : kExogenous) row.push_back(float(ahead[k][c]));
          forecast.push_back(std::move(row));
        }
        const std::vector<float> now(obs.begin(), obs.end());
        agents::PlanRequest request;
        request.obs = now;
        request.horizon = HeatingPlant::kStepsPerDay - t;
        request.exogenous = kExogenous;
        request.forecast = forecast;
        request.known_reward = known_reward;
        if (last_plan.size() > 1) {
          std::vector<agents::Action> shifted(last_plan.begin() + 1, last_plan.end());
          shifted.resize(static_cast<std::size_t>(request.horizon), shifted.back());
          request.candidates.push_back(std::move(shifted));
        }
        if (dp_every > 0 && t % dp_every == 0) {  // the dynamic programming's plan, on the inputs the forecast says
          std::vector<HeatingPlant::Inputs> inputs;
          Eigen::RowVectorXd row = Eigen::Map<const Eigen::RowVectorXf>(now.data(), HeatingPlant::kObsDim).cast<double>();
          for (int k = 0; k < request.horizon; ++k) {
            if (k > 0) {
              for (std::size_t c = 0; c < kExogenous.size(); ++c) row(kExogenous[c]) = forecast[k - 1][c];
            }
            inputs.push_back(inputs_of(row, model.solar_peak()));
          }
          std::vector<agents::Action> planned;
          for (const auto& a : bench::heating_planned_actions(inputs, dp_grid, obs[0], obs[1])) {
            planned.push_back({static_cast<int>(a.level), {static_cast<float>(a.split)}});
          }
          request.candidates.insert(request.candidates.begin(), std::move(planned));
        }
        const agents::Plan plan = cem.plan(model, request);
        plan_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - began).count());
        last_plan = plan.actions;
        const agents::Action& a = plan.actions.front();
        const auto step = plant.step({double(a.discrete), a.continuous[0]});
        day_return += step.reward / eval_days;
        violation += plant.last_cost().violation_kh / eval_days;
        obs = step.obs;
      }
    }
    std::sort(plan_ms.begin(), plan_ms.end());
    const nlohmann::json line{{"seed", seed}, {"eval_days", eval_days}, {"return", day_return}, {"violation_kh", violation},
                              {"model", known_sun ? "exact, the day's sun" : "exact, the mean sun"},
                              {"iterations", planner.iterations}, {"refine_sweeps", planner.refine_sweeps},
                              {"block", planner.block}, {"comfort_margin", margin},
                              {"samples", planner.samples}, {"elites", planner.elites},
                              {"value_states", planner.value_states}, {"value_levels", planner.value_levels},
                              {"dp_candidate_every", dp_every},
                              {"plan_ms_median", bench::median(plan_ms)}, {"plan_ms_p99", plan_ms[plan_ms.size() * 99 / 100]}};
    std::cout << line.dump() << std::endl;
  }
  return 0;
}
