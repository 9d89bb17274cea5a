// Episode bookkeeping shared by every run loop: returns, the solved rules, and the
// per-episode and summary JSON objects the executables print (README: tcrl-train).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tcrl::clients {

// Solved when the mean of the last `window` returns passes `threshold`.
struct SolveRule {
  int window = 10;
  double threshold = 0.0;
  bool strictly_above = true;  // ">" (the reference code's 490) rather than ">=" (the paper's text)

  // As text: "mean of the last 10 returns > 490".
  std::string text() const;
};

// tcrl's rule for cart-pole, from the paper's reference code (mean of the last 10 > 490;
// the paper's text says "490 or more", which the paper preset uses); for pendulum tcrl's
// own (mean of the last 10 >= -200). Throws std::invalid_argument for an unknown env.
SolveRule default_rule(const std::string& env);
// Gymnasium's reward_threshold rule (cart-pole: mean of last 100 >= 475); none for pendulum.
std::optional<SolveRule> gymnasium_rule(const std::string& env);

class RunReport {
 public:
  // rule: none for the env's default_rule().
  RunReport(std::string env, std::string algo, std::uint64_t seed, std::optional<SolveRule> rule = std::nullopt);

  // Records a finished episode: its true (unshaped) return, its length, and the total env
  // steps when it ended. Returns the per-episode JSON line.
  nlohmann::json add_episode(double episode_return, int length, std::int64_t end_step);

  void set_eval_returns(std::vector<double> returns) { eval_returns_ = std::move(returns); }

  // The summary object (without the {"summary": ...} wrapper); extra fields are merged in.
  nlohmann::json summary(std::int64_t steps, double wall_s, const nlohmann::json& extra) const;

  bool solved() const { return solved_at_step_.has_value(); }
  std::optional<std::int64_t> solved_at_step() const { return solved_at_step_; }
  // Mean of the last n returns (fewer if fewer episodes); 0 with no episodes.
  double mean_last(int n) const;
  const std::vector<double>& returns() const { return returns_; }

 private:
  static bool passes(const SolveRule& rule, const std::vector<double>& returns);

  std::string env_;
  std::string algo_;
  std::uint64_t seed_;
  SolveRule rule_;
  std::optional<SolveRule> gym_rule_;
  std::vector<double> returns_;
  std::optional<std::int64_t> solved_at_step_;
  std::optional<std::int64_t> gym_solved_at_step_;
  std::vector<double> eval_returns_;
};

}  // namespace tcrl::clients
