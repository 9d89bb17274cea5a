#include "clients/run_report.h"

#include <limits>

#include <numeric>
#include <sstream>
#include <stdexcept>

namespace tcrl::clients {

std::string SolveRule::text() const {
  std::ostringstream out;
  out << "mean of the last " << window << " returns " << (strictly_above ? "> " : ">= ") << threshold;
  return out.str();
}

SolveRule default_rule(const std::string& env) {
  if (env == "cartpole") return {10, 490.0, true};
  if (env == "pendulum") return {10, -200.0, false};
  // The building plants, and FMUs whose map gives no solved_mean_return, have no solved
  // state: runs go on for their step budget.
  if (env.rfind("cooling", 0) == 0 || env.rfind("heating", 0) == 0 || env.rfind("fmu", 0) == 0) {
    return {10, std::numeric_limits<double>::infinity(), false};
  }
  throw std::invalid_argument("no solve rule for environment \"" + env + "\"");
}

std::optional<SolveRule> gymnasium_rule(const std::string& env) {
  if (env == "cartpole") return SolveRule{100, 475.0, false};
  return std::nullopt;
}

RunReport::RunReport(std::string env, std::string algo, std::uint64_t seed, std::optional<SolveRule> rule)
    : env_(std::move(env)),
      algo_(std::move(algo)),
      seed_(seed),
      rule_(rule ? *rule : default_rule(env_)),
      gym_rule_(gymnasium_rule(env_)) {}

bool RunReport::passes(const SolveRule& rule, const std::vector<double>& returns) {
  if (static_cast<int>(returns.size()) < rule.window) return false;
  const double mean =
      std::accumulate(returns.end() - rule.window, returns.end(), 0.0) / rule.window;
  return rule.strictly_above ? mean > rule.threshold : mean >= rule.threshold;
}

double RunReport::mean_last(int n) const {
  if (returns_.empty()) return 0.0;
  const auto count = std::min<std::size_t>(returns_.size(), static_cast<std::size_t>(n));
  return std::accumulate(returns_.end() - count, returns_.end(), 0.0) / count;
}

nlohmann::json RunReport::add_episode(double episode_return, int length, std::int64_t end_step) {
  returns_.push_back(episode_return);
  if (!solved_at_step_ && passes(rule_, returns_)) solved_at_step_ = end_step;
  if (gym_rule_ && !gym_solved_at_step_ && passes(*gym_rule_, returns_)) {
    gym_solved_at_step_ = end_step;
  }
  return {{"episode", returns_.size()},
          {"return", episode_return},
          {"length", length},
          {"step", end_step},
          {"mean_10", mean_last(10)}};
}

nlohmann::json RunReport::summary(std::int64_t steps, double wall_s,
                                  const nlohmann::json& extra) const {
  auto optional_step = [](const std::optional<std::int64_t>& s) {
    return s ? nlohmann::json(*s) : nlohmann::json(nullptr);
  };
  nlohmann::json s = {
      {"env", env_},
      {"algo", algo_},
      {"seed", seed_},
      {"steps", steps},
      {"episodes", returns_.size()},
      {"wall_s", wall_s},
      {"env_steps_per_s", wall_s > 0 ? steps / wall_s : 0.0},
      {"solved", solved()},
      {"solve_rule", rule_.text()},
      {"solved_at_step", optional_step(solved_at_step_)},
      {"gym_solved", gym_rule_ ? nlohmann::json(gym_solved_at_step_.has_value()) : nlohmann::json(nullptr)},
      {"gym_solved_at_step", optional_step(gym_solved_at_step_)},
      {"returns", returns_},
      {"final_mean_return", mean_last(10)},
      {"eval_returns", eval_returns_},
      {"eval_mean_return",
       eval_returns_.empty() ? nlohmann::json(nullptr)
                             : nlohmann::json(std::accumulate(eval_returns_.begin(), eval_returns_.end(), 0.0) /
                                              eval_returns_.size())},
  };
  if (extra.is_object()) s.update(extra);
  return s;
}

}  // namespace tcrl::clients
