// What the cooling plant's model benchmarks (tcrl-bench-plant-model, tcrl-bench-plant-planner)
// share: their common options (seeds, training and evaluation days, the incumbent rule and
// the identification's perturbations, the tariff products) and the conversions between the
// plant's types and the agents'.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "agents/action.h"
#include "bench/plants/cooling_identification.h"
#include "envs/cooling.h"
#include "envs/incumbent.h"

namespace tcrl::bench {

struct CoolingModelRuns {
  std::vector<std::uint64_t> seeds;  // empty: 101 to 110
  int days = 14, eval_days = 5;
  std::string rule_text;
  Perturbation perturbation;
  std::vector<int> tariffs;

  void add_options(CLI::App& app) {
    app.add_option("--seeds", seeds, "seeds, space-separated (default 101 to 110)")->expected(1, -1);
    app.add_option("--days", days, "training days the model learns from (default 14)")->check(CLI::Range(1, 3650));
    app.add_option("--eval-days", eval_days, "evaluation days it is judged on (default 5)")->check(CLI::Range(1, 365));
    app.add_option("--rule", rule_text,
                   "the incumbent rule's nine parameters, comma-separated (default: the simple baseline)");
    app.add_option("--perturb-setpoint", perturbation.setpoint_probability,
                   "as tcrl-bench-plant-reference's (default 0.2)")
        ->check(CLI::Range(0.0, 1.0));
    app.add_option("--perturb-valve", perturbation.valve_noise, "as tcrl-bench-plant-reference's (default 0.3)")
        ->check(CLI::Range(0.0, 2.0));
    app.add_option("--tariffs", tariffs,
                   "observation components the linear model's features are also multiplied by (4: the price; "
                   "default none)");
  }

  std::vector<std::uint64_t> seed_list() const {
    if (!seeds.empty()) return seeds;
    std::vector<std::uint64_t> out;
    for (std::uint64_t s = 101; s <= 110; ++s) out.push_back(s);
    return out;
  }

  // The rule of --rule, else the simple baseline; throws std::invalid_argument naming a bad
  // parameter (envs::make_incumbent checks the count and finiteness).
  envs::Incumbent incumbent() const {
    if (rule_text.empty()) return envs::make_incumbent("cooling", std::nullopt);
    std::vector<double> values;
    std::stringstream parts(rule_text);
    for (std::string part; std::getline(parts, part, ',');) {
      std::size_t used = 0;
      try {
        values.push_back(std::stod(part, &used));
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != part.size()) throw std::invalid_argument("--rule: \"" + part + "\" is not a number");
    }
    return envs::make_incumbent("cooling", values);
  }
};

inline const agents::ActionSpace kCoolingSpace{envs::CoolingPlant::kSetpoints, {-1.0f, -1.0f}, {1.0f, 1.0f}};

inline std::vector<float> floats(const envs::CoolingPlant::Obs& o) { return {o.begin(), o.end()}; }

inline agents::Action agent_action(const envs::CoolingPlant::Action& a) {
  return {a.setpoint, {static_cast<float>(a.valve[0]), static_cast<float>(a.valve[1])}};
}

}  // namespace tcrl::bench
