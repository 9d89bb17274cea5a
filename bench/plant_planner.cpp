// tcrl-bench-plant-planner: the model-based route on the cooling plant, before it is a
// server algorithm. Per seed, the server's linear plant model (agents/plant_model.h) learns
// from the seed's training days, acted by the incumbent rule with the identification's
// perturbations (bench/plants/cooling_identification.h); then on the seed's evaluation
// days the CEM planner (agents/planner.h) plans at every step with it and the forecast MPC's
// forecast (bench/plants/cooling_oracle.h), applies the first action, and the model goes on
// learning from what happened. Nothing of the plant's equations is given: the model learns
// the dynamics and the energy's cost; the reward's comfort part (the band and its price),
// which the operator wrote, is given as a formula. Candidates: the last plan shifted by a step, and the incumbent's
// action held. One JSON line per seed with the days' mean return and comfort violation and
// the planning time per decision.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "agents/planner.h"
#include "agents/plant_model.h"
#include "bench/median.h"
#include "bench/plants/cooling_identification.h"
#include "bench/plants/cooling_model_runs.h"
#include "bench/plants/cooling_oracle.h"
#include "envs/environment.h"

namespace {

using namespace tcrl;
using envs::CoolingPlant;

using bench::agent_action;
using bench::floats;

agents::Action agent_action(const envs::EnvAction& a) {
  return {a.discrete, {float(a.continuous.at(0)), float(a.continuous.at(1))}};
}
CoolingPlant::Action plant_action(const agents::Action& a) { return {a.discrete, {a.continuous[0], a.continuous[1]}}; }

const std::vector<int> kExogenous = {2, 3, 4, 5, 6};  // the loads, the price, the hour's sine and cosine

// The reward's comfort part, which the operator writes down (the band and its price): the
// model learns the rest, the energy's cost, which no observation shows.
double comfort_reward(double zone1, double zone2) {
  return -CoolingPlant::kComfortPrice * CoolingPlant::kStepHours *
         (CoolingPlant::comfort_violation(zone1) + CoolingPlant::comfort_violation(zone2));
}

float learned_part(double reward, const CoolingPlant::Obs& next) {
  return static_cast<float>(reward - comfort_reward(next[0], next[1]));
}

void add_comfort(const Eigen::MatrixXd&, const Eigen::MatrixXd& next, Eigen::VectorXd& reward) {
  for (Eigen::Index i = 0; i < next.rows(); ++i) reward(i) += comfort_reward(next(i, 0), next(i, 1));
}

// The plant's own equations as a planning model, energy cost only (the comfort part is
// added as for the learned model): how well the planner's search does when the model is
// perfect. The loads and price come from the rolled-out observation, the forecast's.
class ExactCoolingModel final : public agents::PlanningModel {
 public:
  int obs_dim() const override { return CoolingPlant::kObsDim; }
  void predict_batch(const Eigen::MatrixXd& obs, const std::vector<agents::Action>& actions, Eigen::MatrixXd& next,
                     Eigen::VectorXd& reward) const override {
    next = obs;
    reward.resize(obs.rows());
    for (Eigen::Index r = 0; r < obs.rows(); ++r) {
      const agents::Action& a = actions[static_cast<std::size_t>(r)];
      const double supply = CoolingPlant::supply_temperature(a.discrete);
      double power = 0;
      for (int i = 0; i < CoolingPlant::kSites; ++i) {
        const auto site = CoolingPlant::site_step(i, obs(r, i), obs(r, 2 + i), supply, a.continuous[i]);
        next(r, i) = site.next_zone;
        power += site.electric_kw;
      }
      reward(r) = -power * CoolingPlant::kStepHours * obs(r, 4);
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The model-based route on the cooling plant: a linear plant model learned from days of the\n"
               "incumbent's perturbed operation, then a CEM planner with the forecast. One JSON line per seed.",
               "tcrl-bench-plant-planner"};
  bench::CoolingModelRuns runs;
  runs.add_options(app);
  agents::PlannerSettings planner;
  planner.horizon = CoolingPlant::kStepsPerDay;
  app.add_option("--horizon", planner.horizon, "steps planned, at most to the day's end (default 96)")
      ->check(CLI::Range(1, CoolingPlant::kStepsPerDay));
  app.add_option("--samples", planner.samples, "sequences per CEM iteration (default 256)")->check(CLI::Range(2, 65536));
  app.add_option("--iterations", planner.iterations, "CEM iterations (default 4)")->check(CLI::Range(1, 100));
  app.add_option("--elites", planner.elites, "elites per refit (default 32)")->check(CLI::Range(1, 65536));
  planner.block = 4;
  bool exact_model = false;
  app.add_flag("--exact-model", exact_model,
               "plan with the plant's own equations instead of the learned model: the search's own limit");
  app.add_option("--block", planner.block, "steps a sampled action is held (default 4, an hour)")->check(CLI::Range(1, 96));
  app.add_option("--sigma", planner.sigma, "the first refit's spread, in half-ranges (default 0.5)")
      ->check(CLI::Range(0.001, 2.0));
  int model_order = 2;
  app.add_option("--model-order", model_order, "the linear model's order: 2 (pairs) or 3 (with the triples; default 2)")
      ->check(CLI::Range(2, 3));
  app.add_option("--refine-sweeps", planner.refine_sweeps, "sweeps of block-wise local search after the sampling (default 0)")
      ->check(CLI::Range(0, 100));
  app.add_option("--value-states", planner.value_states, "states of the fitted-value plan (default 0: none)")
      ->check(CLI::Range(0, 65536));
  app.add_option("--value-levels", planner.value_levels, "the fitted-value plan's values per valve (default 3)")
      ->check(CLI::Range(2, 50));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    const envs::Incumbent incumbent = runs.incumbent();
    const int days = runs.days, eval_days = runs.eval_days;
    const auto& tariffs = runs.tariffs;
    const agents::ActionSpace& space = bench::kCoolingSpace;
    for (const std::uint64_t seed : runs.seed_list()) {
      const auto start = std::chrono::steady_clock::now();
      const auto train = bench::identification_days(incumbent, seed, days, runs.perturbation);
      agents::LinearPlantModel model(CoolingPlant::kObsDim, space, 1.0, 1e4, tariffs, model_order);
      const ExactCoolingModel exact;
      const agents::PlanningModel& planning = exact_model ? static_cast<const agents::PlanningModel&>(exact) : model;
      for (const auto& r : train.records) {
        model.learn(floats(r.obs), agent_action(r.action), learned_part(r.reward, r.next_obs), floats(r.next_obs));
      }
      agents::CemPlanner cem(space, planner, seed);
      CoolingPlant plant;
      double day_return = 0, violation = 0;
      std::vector<double> plan_ms;
      for (int d = 0; d < eval_days; ++d) {
        CoolingPlant::Obs obs = d == 0 ? plant.reset(seed + envs::kEvalSeedOffset) : plant.reset();
        std::vector<agents::Action> last_plan;
        for (int t = 0; t < CoolingPlant::kStepsPerDay; ++t) {
          const auto began = std::chrono::steady_clock::now();
          const std::vector<CoolingPlant::Obs> ahead = plant.expected_observations();
          std::vector<std::vector<float>> forecast;
          for (std::size_t k = 1; k < ahead.size(); ++k) {
            std::vector<float> row;
            for (int c : kExogenous) row.push_back(float(ahead[k][c]));
            forecast.push_back(std::move(row));
          }
          agents::PlanRequest request;
          const std::vector<float> now = floats(obs);
          request.obs = now;
          request.horizon = std::min(planner.horizon, CoolingPlant::kStepsPerDay - t);
          request.exogenous = kExogenous;
          request.forecast = forecast;
          request.known_reward = add_comfort;
          if (last_plan.size() > 1) {
            std::vector<agents::Action> shifted(last_plan.begin() + 1, last_plan.end());
            shifted.resize(static_cast<std::size_t>(request.horizon), shifted.back());
            request.candidates.push_back(std::move(shifted));
          }
          const agents::Action held = agent_action(incumbent(std::vector<double>(obs.begin(), obs.end())));
          request.candidates.push_back(std::vector<agents::Action>(static_cast<std::size_t>(request.horizon), held));
          const agents::Plan plan = cem.plan(planning, request);
          plan_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - began).count());
          last_plan = plan.actions;
          const auto step = plant.step(plant_action(plan.actions.front()));
          model.learn(now, plan.actions.front(), learned_part(step.reward, step.obs), floats(step.obs));
          day_return += step.reward / eval_days;
          violation += plant.last_cost().violation_kh / eval_days;
          obs = step.obs;
        }
      }
      std::sort(plan_ms.begin(), plan_ms.end());
      nlohmann::json line{{"seed", seed}, {"days", days}, {"eval_days", eval_days}, {"return", day_return},
                          {"violation_kh", violation}, {"training_days", {{"return", train.mean_return},
                                                                          {"violation_kh", train.violation_kh}}},
                          {"horizon", planner.horizon}, {"samples", planner.samples},
                          {"iterations", planner.iterations}, {"elites", planner.elites}, {"block", planner.block}, {"sigma", planner.sigma}, {"refine_sweeps", planner.refine_sweeps}, {"value_states", planner.value_states}, {"value_levels", planner.value_levels}, {"model", exact_model ? "exact" : "linear"}, {"model_order", model_order}, {"tariffs", tariffs},
                          {"plan_ms_median", bench::median(plan_ms)},
                          {"plan_ms_p99", plan_ms[plan_ms.size() * 99 / 100]},
                          {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
      std::cout << line.dump() << std::endl;
    }
  } catch (const std::exception& e) {
    std::cerr << "tcrl-bench-plant-planner: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
