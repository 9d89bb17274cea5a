// tcrl-bench-plant-model: how well the server's linear plant model (agents/plant_model.h)
// learns the cooling plant from days of its data, against the grey-box model a building
// engineer fits (bench/plants/cooling_identification.h). Per seed it learns from the
// seed's training days, acted by the incumbent with the identification's perturbations,
// and is then judged on the seed's evaluation days, acted the same way: the one-step error
// of each zone temperature and of the reward, and the error of a whole day predicted open
// loop from its first step (the zones rolled out with the model, the loads, price and hour
// taken from the day itself, as a perfect forecast would give them). One JSON line per seed.
#include <chrono>
#include <cmath>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "agents/plant_model.h"
#include "bench/plants/cooling_identification.h"
#include "bench/plants/cooling_model_runs.h"
#include "envs/environment.h"

namespace {

using namespace tcrl;
using envs::CoolingPlant;

using bench::agent_action;
using bench::floats;

struct Errors {
  double zone_one_step = 0, reward_one_step = 0;  // RMSE over every step: K, €
  double zone_day = 0;                            // RMSE over the open-loop day's steps, K
  double day_cost_error = 0;                      // |predicted - real| day cost / real, mean over days
};

Errors judge(const agents::LinearPlantModel& model, const std::vector<bench::CoolingRecord>& days) {
  Errors e;
  const int n = static_cast<int>(days.size());
  const int per_day = CoolingPlant::kStepsPerDay;
  double zone_sq = 0, reward_sq = 0, day_sq = 0;
  for (int d = 0; d < n / per_day; ++d) {
    std::vector<float> rolled = floats(days[d * per_day].obs);
    double real_cost = 0, predicted_cost = 0;
    for (int t = 0; t < per_day; ++t) {
      const bench::CoolingRecord& r = days[d * per_day + t];
      const agents::Action a = agent_action(r.action);
      const auto one = model.predict(floats(r.obs), a);
      for (int i = 0; i < CoolingPlant::kSites; ++i) zone_sq += std::pow(one.next_obs[i] - r.next_obs[i], 2);
      reward_sq += std::pow(one.reward - r.reward, 2);
      // Open loop: the zones from the model's own last prediction, the rest from the day.
      std::vector<float> input = floats(r.obs);
      for (int i = 0; i < CoolingPlant::kSites; ++i) input[i] = rolled[i];
      const auto ahead = model.predict(input, a);
      for (int i = 0; i < CoolingPlant::kSites; ++i) {
        rolled[i] = ahead.next_obs[i];
        day_sq += std::pow(rolled[i] - r.next_obs[i], 2);
      }
      real_cost -= r.reward;
      predicted_cost -= ahead.reward;
    }
    e.day_cost_error += std::abs(predicted_cost - real_cost) / real_cost / (n / per_day);
  }
  e.zone_one_step = std::sqrt(zone_sq / (n * CoolingPlant::kSites));
  e.reward_one_step = std::sqrt(reward_sq / n);
  e.zone_day = std::sqrt(day_sq / (n * CoolingPlant::kSites));
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"How well the server's linear plant model learns the cooling plant from days of its data, against\n"
               "the grey-box model an engineer fits: one JSON line per seed.",
               "tcrl-bench-plant-model"};
  bench::CoolingModelRuns runs;
  double forgetting = 1.0;
  runs.add_options(app);
  app.add_option("--forgetting", forgetting, "the linear model's forgetting factor (default 1)")->check(CLI::Range(0.5, 1.0));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    const envs::Incumbent incumbent = runs.incumbent();
    const int days = runs.days, eval_days = runs.eval_days;
    const auto& perturbation = runs.perturbation;
    const auto& tariffs = runs.tariffs;
    const agents::ActionSpace& space = bench::kCoolingSpace;
    for (const std::uint64_t seed : runs.seed_list()) {
      const auto start = std::chrono::steady_clock::now();
      const auto train = bench::identification_days(incumbent, seed, days, perturbation);
      const auto held_out = bench::identification_days(incumbent, seed + envs::kEvalSeedOffset, eval_days, perturbation);
      agents::LinearPlantModel model(CoolingPlant::kObsDim, space, forgetting, 1e4, tariffs);
      for (const auto& r : train.records) model.learn(floats(r.obs), agent_action(r.action), float(r.reward), floats(r.next_obs));
      const Errors linear = judge(model, held_out.records);
      nlohmann::json grey_box;
      try {
        const bench::IdentifiedCooling fitted(train.records);
        grey_box = {{"zone_one_step_k", fitted.zone_rmse()}, {"power_one_step_kw", fitted.power_rmse()}};
      } catch (const std::invalid_argument& e) {
        grey_box = {{"error", e.what()}};  // too few informative steps: the linear model is still judged
      }
      nlohmann::json line{{"seed", seed}, {"days", days}, {"eval_days", eval_days}, {"forgetting", forgetting},
                          {"linear", {{"zone_one_step_k", linear.zone_one_step},
                                      {"reward_one_step", linear.reward_one_step},
                                      {"zone_day_open_loop_k", linear.zone_day},
                                      {"day_cost_error", linear.day_cost_error},
                                      {"features", agents::PlantFeatures(CoolingPlant::kObsDim, space, tariffs).size()}}},
                          {"grey_box", grey_box},
                          {"training_days", {{"return", train.mean_return}, {"violation_kh", train.violation_kh}}},
                          {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
      std::cout << line.dump() << std::endl;
    }
  } catch (const std::exception& e) {
    std::cerr << "tcrl-bench-plant-model: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
