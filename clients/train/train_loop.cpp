#include "clients/train/train_loop.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "agents/agent_factory.h"
#include "agents/online_learner.h"
#include "clients/episode_runner.h"
#include "clients/forecast.h"
#include "clients/residual.h"
#include "clients/shadow.h"

namespace tcrl::clients {
namespace {

// {n}, {low, high}, or both for a hybrid env.
agents::ActionSpace action_space(const envs::EnvSpec& spec) {
  return {spec.n_actions, {spec.low.begin(), spec.low.end()}, {spec.high.begin(), spec.high.end()}};
}

std::string indices_text(const std::vector<int>& indices) {
  std::string text;
  for (int i : indices) text += (text.empty() ? "" : ",") + std::to_string(i);
  return text;
}

envs::EnvAction to_env_action(const agents::Action& a) {
  return {a.discrete, {a.continuous.begin(), a.continuous.end()}};
}

agents::Action to_agent_action(const envs::EnvAction& a) {
  return {a.discrete, {a.continuous.begin(), a.continuous.end()}};
}

// An agent in this process, learning through the same core as a server session
// (agents/online_learner.h), so a run here and one through tcrl-server --learner sync take
// the same actions.
class AgentController final : public Controller {
 public:
  // env_exogenous: what the env's forecast gives (EnvSpec::exogenous). Throws
  // std::invalid_argument when the policy reads a forecast of other signals.
  AgentController(std::unique_ptr<agents::Agent> agent, const std::string& algo,
                  const agents::Settings& settings, std::uint64_t seed, const std::vector<int>& env_exogenous)
      : algo_(algo), settings_(settings), core_(std::move(agent), seed) {
    const std::vector<int> wanted = core_.policy().forecast_shape().exogenous;
    if (!wanted.empty() && !env_exogenous.empty() && wanted != env_exogenous) {
      throw std::invalid_argument("--algo " + algo + " reads a forecast of observations " + indices_text(wanted) +
                                  " (exogenous), but the env forecasts " + indices_text(env_exogenous) +
                                  ": set exogenous to the env's");
    }
  }

  envs::EnvAction begin_episode(const std::vector<double>& obs) override {
    raw_obs_ = obs;
    core_.begin_episode(raw_obs_, stream_);
    return choose();
  }

  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward, bool terminated,
                                      bool truncated) override {
    ++env_steps_;
    core_.learn({raw_obs_, action_, reward, obs, terminated, truncated});
    if (terminated || truncated) return std::nullopt;
    raw_obs_ = obs;
    return choose();
  }

  // Identification: the plant received action instead, and the next step learns with it.
  void apply_instead(const envs::EnvAction& action) override {
    action_ = to_agent_action(action);
  }

  envs::EnvAction greedy(const std::vector<double>& obs) override {
    agents::Policy& acting = acting_kept_ ? *kept_->policy : core_.policy();
    return to_env_action(
        acting.act({.obs = obs, .ahead = forecast_, .explore = false, .env_steps = env_steps_,
                    .incumbent = incumbent(), .steps_left = steps_left_},
                   eval_stream_));
  }
  void see_ahead(Lookahead ahead) override {
    const agents::Policy::ForecastShape shape = core_.policy().forecast_shape();
    forecast_ = fitted_forecast(std::move(ahead.forecast), shape.width(), shape.rows, ahead.steps_left);
    steps_left_ = ahead.steps_left;
    incumbent_ = ahead.incumbent ? std::optional(to_agent_action(*ahead.incumbent)) : std::nullopt;
  }
  bool looks_ahead() const override { return core_.policy().forecast_shape().rows > 0; }

  // A copy of the acting nets and of the input scaling they act through.
  void keep_greedy() override {
    if (!kept_) {
      kept_ = std::make_unique<KeptPolicy>(KeptPolicy{core_.feed().scaler(), core_.agent().make_policy(0)});
      kept_->policy->set_input_scaler(&kept_->scaler);
    }
    kept_->scaler = core_.feed().scaler();
    core_.agent().publish(*kept_->policy);
  }
  void act_with_kept() override {
    if (!kept_) throw std::logic_error("act_with_kept() before keep_greedy()");
    acting_kept_ = true;
  }

  nlohmann::json summary_fields() override {
    const agents::AgentStats s = core_.agent().stats();
    nlohmann::json config = nlohmann::json::object();
    for (const auto& field : agents::describe_config(algo_, settings_)) config[field.name] = field.value;
    nlohmann::json fields = {{"updates", s.gradient_steps},
                             {"target_updates", s.target_updates},
                             {"skipped_target_updates", s.skipped_target_updates},
                             {"last_td_loss", s.last_td_loss},
                             {"last_tc_loss", s.last_tc_loss},
                             {"act_ms", act_times()},
                             {"config", config}};
    // A model-based agent's prediction errors, as a session's stats give them.
    if (!s.model_rmse.empty()) fields["model_rmse"] = s.model_rmse;
    if (!s.model_horizon_rmse.empty()) {
      fields["model_horizon_error"] = {
          {"steps", s.model_horizon}, {"windows", s.model_horizon_windows}, {"rmse", s.model_horizon_rmse}};
    }
    return fields;
  }

 private:
  // The training acts' time after the warm-up, median and p99: a planner's cost per decision.
  nlohmann::json act_times() const {
    if (act_ms_.empty()) return nullptr;
    std::vector<double> sorted = act_ms_;
    std::sort(sorted.begin(), sorted.end());
    return {{"median", sorted[sorted.size() / 2]}, {"p99", sorted[sorted.size() * 99 / 100]}, {"acts", sorted.size()}};
  }
  envs::EnvAction choose() {
    const auto began = std::chrono::steady_clock::now();
    action_ = core_.policy().act(
        {.obs = raw_obs_, .ahead = forecast_, .explore = true, .env_steps = env_steps_, .incumbent = incumbent(),
         .steps_left = steps_left_},
        stream_);
    if (env_steps_ >= core_.agent().learning_starts()) {  // past the warm-up's random actions
      act_ms_.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - began).count());
    }
    return to_env_action(action_);
  }

  std::string algo_;
  agents::Settings settings_;
  agents::OnlineLearner core_;
  agents::ActorSlot stream_, eval_stream_;
  agents::Action action_;
  std::int64_t env_steps_ = 0;  // transitions so far, held ones included: what the policy acts with
  std::vector<double> raw_obs_;
  std::vector<double> forecast_;  // the env's, for a policy that plans with one
  std::int64_t steps_left_ = 0;   // the episode's, for a policy that plans
  std::optional<agents::Action> incumbent_;  // the incumbent's action now, for a planner to weigh
  const agents::Action* incumbent() const { return incumbent_ ? &*incumbent_ : nullptr; }
  std::vector<double> act_ms_;
  struct KeptPolicy {
    agents::InputScaler scaler;
    std::unique_ptr<agents::Policy> policy;
  };
  std::unique_ptr<KeptPolicy> kept_;  // --keep-best: the best validated policy
  bool acting_kept_ = false;          // greedy() acts with kept_
};

}  // namespace

nlohmann::json train(const RunOptions& options, const agents::Settings& settings,
                     const EpisodeCallback& on_episode) {
  const envs::EnvSpec spec = learner_spec(options);
  const auto controller = with_shadow(
      options, spec,
      with_residual(options, std::make_unique<AgentController>(
                                 agents::make_agent({options.algo, spec.obs_dim, action_space(spec), settings, options.seed}),
                                 options.algo, settings, options.seed, spec.exogenous)));
  return run_episodes(options, *controller, on_episode);
}

}  // namespace tcrl::clients
