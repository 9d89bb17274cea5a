#include "clients/episode_runner.h"

#include <chrono>
#include <fstream>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <utility>

#include "clients/run_report.h"

namespace tcrl::clients {
namespace {

using envs::kEvalSeedOffset;

struct Evaluation {
  std::vector<double> returns;
  nlohmann::json totals = nlohmann::json::object();  // the env's episode totals, mean over episodes
};

// The --trace CSV: a header, then one row per greedy step. Opened before training, so a
// path that cannot be written fails before the run, not after it.
class EvaluationTrace {
 public:
  explicit EvaluationTrace(const std::string& path) {
    if (path.empty()) return;
    out_.open(path);
    if (!out_) throw std::invalid_argument("--trace " + path + ": cannot write the file");
    out_.precision(10);  // raw plant signals (watt-hours in the 1e5) keep their digits
    path_ = path;
  }
  void row(int episode, int step, const std::vector<double>& obs, const envs::EnvAction& action, double reward) {
    if (path_.empty()) return;
    if (!header_written_) {
      out_ << "episode,step";
      for (std::size_t i = 0; i < obs.size(); ++i) out_ << ",obs" << i;
      if (action.discrete >= 0) out_ << ",action";
      for (std::size_t i = 0; i < action.continuous.size(); ++i) out_ << ",action" << i;
      out_ << ",reward\n";
      header_written_ = true;
    }
    out_ << episode << ',' << step;
    for (double x : obs) out_ << ',' << x;
    if (action.discrete >= 0) out_ << ',' << action.discrete;
    for (double x : action.continuous) out_ << ',' << x;
    out_ << ',' << reward << '\n';
    if (!out_) throw std::runtime_error("--trace " + path_ + ": writing failed");
  }

 private:
  std::ofstream out_;
  std::string path_;
  bool header_written_ = false;
};

// Tells a controller that plans what lies ahead: the env's forecast, when it forecasts
// anything (a day's rollout of the env's inputs: not for every step, nor every controller),
// and how many actions the episode has left before the env truncates it.
// With an incumbent (--incumbent-candidate), also its action on obs, the observation the
// controller acts on next.
void tell_ahead(Controller& controller, const envs::Environment& env, const std::vector<double>& obs,
                const std::optional<envs::Incumbent>& incumbent) {
  if (!controller.looks_ahead()) return;
  const envs::EnvSpec& spec = env.spec();
  const std::int64_t left = spec.max_episode_steps > 0 ? spec.max_episode_steps - env.elapsed_steps() : 0;
  controller.see_ahead({spec.exogenous.empty() ? std::vector<double>{} : env.forecast(), std::max<std::int64_t>(left, 0),
                        incumbent ? std::optional<envs::EnvAction>((*incumbent)(obs)) : std::nullopt});
}

// The incumbent whose actions a planner weighs (--incumbent-candidate): one per run of
// episodes, so a rule that keeps state sees one plant's steps in order.
std::optional<envs::Incumbent> candidate_incumbent(const RunOptions& options) {
  if (!options.incumbent_candidate) return std::nullopt;
  return incumbent_of(options);
}

// Greedy episodes of the run's env: the first starts from reset(first_seed), the others follow
// it. Each row of trace is the observation an action was chosen on, the action, and the
// reward it earned.
Evaluation evaluate(Controller& controller, const RunOptions& options, std::uint64_t first_seed, int episodes,
                    EvaluationTrace& trace) {
  auto env = make_environment(options);
  const std::optional<envs::Incumbent> incumbent = candidate_incumbent(options);
  Evaluation evaluation;
  std::vector<double>& returns = evaluation.returns;
  for (int e = 0; e < episodes; ++e) {
    std::vector<double> obs = env->reset(e == 0 ? std::optional<std::uint64_t>(first_seed) : std::nullopt);
    double total = 0.0;
    for (int t = 0;; ++t) {
      tell_ahead(controller, *env, obs, incumbent);
      const envs::EnvAction action = controller.greedy(obs);
      const auto step = env->step(action);
      trace.row(e, t, obs, action, step.reward);
      total += step.reward;
      obs = step.obs;
      if (step.terminated || step.truncated) break;
    }
    returns.push_back(total);
    for (const auto& [name, value] : env->episode_totals()) {
      evaluation.totals[name] = evaluation.totals.value(name, 0.0) + value / episodes;
    }
  }
  return evaluation;
}

// Validation episodes through a controller that keeps the best itself: each is begun and
// stepped as a training one, in the controller's validation mode, with the env's rewards.
std::vector<double> validate_in_episodes(Controller& controller, const RunOptions& options, std::uint64_t first_seed,
                                         int episodes) {
  auto env = make_environment(options);
  const std::optional<envs::Incumbent> incumbent = candidate_incumbent(options);
  std::vector<double> returns;
  controller.set_validation(episodes);
  for (int e = 0; e < episodes; ++e) {
    const std::vector<double> first =
        env->reset(e == 0 ? std::optional<std::uint64_t>(first_seed) : std::nullopt);
    tell_ahead(controller, *env, first, incumbent);
    envs::EnvAction action = controller.begin_episode(first);
    double total = 0.0;
    for (;;) {
      const envs::EnvStep step = env->step(action);
      total += step.reward;
      tell_ahead(controller, *env, step.obs, incumbent);
      const auto next = controller.step(step.obs, step.reward, step.terminated, step.truncated);
      if (step.terminated || step.truncated) break;
      if (!next) throw std::runtime_error("the controller ended a validation episode the env had not ended");
      action = *next;
    }
    returns.push_back(total);
  }
  controller.set_validation(std::nullopt);
  return returns;
}

double mean(const std::vector<double>& values) {
  return std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
}

// --keep-best: validates the greedy policy when due and keeps the best one in the controller.
class BestKeeper {
 public:
  BestKeeper(const RunOptions& options, Controller& controller) : options_(options), controller_(controller) {}

  // After training episode number `episode`, at env step `step`: validates when due and
  // adds the validation's mean return to the episode's line.
  void after_episode(std::int64_t episode, std::int64_t step, nlohmann::json& line) {
    if (options_.keep_best_every <= 0 || episode % options_.keep_best_every != 0) return;
    line["validation_return"] = validate(episode, step);
  }
  // After training: the final policy is validated too (unless it just was), then the
  // controller acts with the best. Returns the summary's "kept_best" (null when off).
  nlohmann::json finish(std::int64_t episodes, std::int64_t step) {
    if (options_.keep_best_every <= 0) return nullptr;
    if (step > 0 && step != last_step_) validate(episodes, step);
    if (!best_) return nullptr;
    controller_.act_with_kept();
    return {{"episode", best_->episode}, {"step", best_->step}, {"validation_return", best_->value},
            {"validations", validations_}};
  }

 private:
  struct Kept {
    std::int64_t episode, step;
    double value;
  };

  double validate(std::int64_t episode, std::int64_t step) {
    const std::uint64_t first_seed = options_.seed + envs::kValidationSeedOffset;
    EvaluationTrace no_trace("");
    const double value =
        controller_.validates_itself()
            ? mean(validate_in_episodes(controller_, options_, first_seed, options_.validation_episodes))
            : mean(evaluate(controller_, options_, first_seed, options_.validation_episodes, no_trace).returns);
    // A controller that validates itself keeps by the same rule: a better mean than the kept one's.
    if (!best_ || value > best_->value) {
      if (!controller_.validates_itself()) controller_.keep_greedy();
      best_ = Kept{episode, step, value};
    }
    last_step_ = step;
    ++validations_;
    return value;
  }

  const RunOptions& options_;
  Controller& controller_;
  std::optional<Kept> best_;
  std::int64_t last_step_ = -1;
  int validations_ = 0;
};

// The plant's incumbent controller: greedy is its action; nothing is learned.
class BaselineController final : public Controller {
 public:
  BaselineController(envs::Incumbent incumbent, std::string name)
      : incumbent_(std::move(incumbent)), name_(std::move(name)) {}
  envs::EnvAction begin_episode(const std::vector<double>& obs) override { return greedy(obs); }
  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double, bool terminated, bool truncated) override {
    if (terminated || truncated) return std::nullopt;
    return greedy(obs);
  }
  envs::EnvAction greedy(const std::vector<double>& obs) override { return incumbent_(obs); }
  nlohmann::json summary_fields() override { return {{"controller", name_}}; }

 private:
  envs::Incumbent incumbent_;
  std::string name_;
};

}  // namespace

nlohmann::json run_episodes(const RunOptions& options, Controller& controller,
                            const EpisodeCallback& on_episode) {
  auto env = make_environment(options);
  EvaluationTrace trace(options.trace);
  RunReport report(options.env, options.algo, options.seed, options.solve_rule);
  BestKeeper best(options, controller);
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  auto elapsed_s = [&] { return std::chrono::duration<double>(Clock::now() - t_start).count(); };

  const std::optional<envs::Incumbent> incumbent = candidate_incumbent(options);
  const std::vector<double> first = env->reset(options.seed);
  tell_ahead(controller, *env, first, incumbent);
  envs::EnvAction action = controller.begin_episode(first);
  double episode_return = 0.0;
  int episode_length = 0;
  std::vector<double> step_rewards;  // the episode's env rewards, with options.step_rewards
  std::int64_t step = 0;
  while (step < options.steps) {
    const envs::EnvStep result = env->step(action);
    ++step;
    double agent_reward = result.reward;
    if (options.early_fall_reward && result.terminated && !result.truncated) {
      agent_reward = *options.early_fall_reward;
    }
    tell_ahead(controller, *env, result.obs, incumbent);
    const auto next = controller.step(result.obs, agent_reward, result.terminated, result.truncated);
    episode_return += result.reward;
    ++episode_length;
    if (options.step_rewards) step_rewards.push_back(result.reward);
    if (result.terminated || result.truncated) {
      auto line = report.add_episode(episode_return, episode_length, step);
      if (options.step_rewards) line["rewards"] = std::exchange(step_rewards, {});
      for (const auto& [name, value] : env->episode_totals()) line["totals"][name] = value;
      best.after_episode(line["episode"].get<std::int64_t>(), step, line);
      if (on_episode) on_episode(line, step / elapsed_s());
      if (options.until_solved && report.solved()) break;
      const std::vector<double> obs = env->reset();
      tell_ahead(controller, *env, obs, incumbent);
      action = controller.begin_episode(obs);
      episode_return = 0.0;
      episode_length = 0;
    } else {
      action = *next;
    }
  }
  nlohmann::json kept_best = best.finish(static_cast<std::int64_t>(report.returns().size()), step);
  const double wall_s = elapsed_s();
  nlohmann::json fields = controller.summary_fields();
  fields["kept_best"] = std::move(kept_best);

  const auto t_eval = Clock::now();
  Evaluation evaluation =
      evaluate(controller, options, options.seed + kEvalSeedOffset, options.eval_episodes, trace);
  report.set_eval_returns(evaluation.returns);
  if (!evaluation.totals.empty()) fields["eval_totals"] = evaluation.totals;
  fields["eval_wall_s"] = std::chrono::duration<double>(Clock::now() - t_eval).count();
  fields["early_fall_reward"] =
      options.early_fall_reward ? nlohmann::json(*options.early_fall_reward) : nlohmann::json(nullptr);
  fields["preset"] = options.preset;
  if (fields.contains("updates") && wall_s > 0) {
    fields["gradient_steps_per_s"] = fields["updates"].get<double>() / wall_s;
  }
  return report.summary(step, wall_s, fields);
}

nlohmann::json run_baseline(const RunOptions& options) {
  BaselineController controller(incumbent_of(options), incumbent_name(options));
  RunOptions evaluation_only = options;
  evaluation_only.steps = 0;
  evaluation_only.algo = "baseline";
  return run_episodes(evaluation_only, controller, nullptr);
}

}  // namespace tcrl::clients
