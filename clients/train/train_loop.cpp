#include "clients/train/train_loop.h"

#include <stdexcept>

#include "agents/agent_factory.h"
#include "agents/scaled_feed.h"
#include "agents/random_streams.h"
#include "clients/episode_runner.h"
#include "clients/residual.h"

namespace tcrl::clients {
namespace {

// {n}, {low, high}, or both for a hybrid env.
agents::ActionSpace action_space(const envs::EnvSpec& spec) {
  return {spec.n_actions, {spec.low.begin(), spec.low.end()}, {spec.high.begin(), spec.high.end()}};
}

envs::EnvAction to_env_action(const agents::Action& a) {
  return {a.discrete, {a.continuous.begin(), a.continuous.end()}};
}

// An agent in this process, run as a server session runs it: inputs scaled through the
// same feed (agents/scaled_feed.h), actions from a policy published after each training,
// so a run here and one through tcrl-server --learner sync take the same actions.
class AgentController final : public Controller {
 public:
  AgentController(std::unique_ptr<agents::Agent> agent, const std::string& algo,
                  const agents::Settings& settings, std::uint64_t seed)
      : agent_(std::move(agent)),
        algo_(algo),
        settings_(settings),
        feed_(agent_->input_config(), agent_->obs_dim(), agent_->learning_starts()),
        policy_(agent_->make_policy(agents::stream_seed(seed, agents::RandomStream::exploration))) {
    policy_->set_input_scaler(&feed_.scaler());
  }

  envs::EnvAction begin_episode(const std::vector<double>& obs) override {
    raw_obs_ = obs;
    feed_.begin_episode(raw_obs_);
    policy_->begin_episode(stream_);
    return choose();
  }

  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward, bool terminated,
                                      bool truncated) override {
    ++env_steps_;
    const auto ready = feed_.add({raw_obs_, action_, reward, obs, terminated, truncated});
    for (const agents::ScaledTransition& t : ready) {
      agent_->observe({t.obs, t.action, t.reward, t.next_obs, t.terminated, t.truncated});
    }
    if (!ready.empty() && agent_->train_due() > 0) agent_->publish(*policy_);
    if (terminated || truncated) return std::nullopt;
    raw_obs_ = obs;
    return choose();
  }

  envs::EnvAction greedy(const std::vector<double>& obs) override {
    agents::Policy& acting = acting_kept_ ? *kept_->policy : *policy_;
    return to_env_action(acting.act(obs, false, eval_stream_, env_steps_));
  }

  // A copy of the acting nets and of the input scaling they act through.
  void keep_greedy() override {
    if (!kept_) {
      kept_ = std::make_unique<KeptPolicy>(KeptPolicy{feed_.scaler(), agent_->make_policy(0)});
      kept_->policy->set_input_scaler(&kept_->scaler);
    }
    kept_->scaler = feed_.scaler();
    agent_->publish(*kept_->policy);
  }
  void act_with_kept() override {
    if (!kept_) throw std::logic_error("act_with_kept() before keep_greedy()");
    acting_kept_ = true;
  }

  nlohmann::json summary_fields() override {
    const agents::AgentStats s = agent_->stats();
    nlohmann::json config = nlohmann::json::object();
    for (const auto& field : agents::describe_config(algo_, settings_)) config[field.name] = field.value;
    return {{"updates", s.gradient_steps},
            {"target_updates", s.target_updates},
            {"skipped_target_updates", s.skipped_target_updates},
            {"last_td_loss", s.last_td_loss},
            {"last_tc_loss", s.last_tc_loss},
            {"config", config}};
  }

 private:
  envs::EnvAction choose() {
    action_ = policy_->act(raw_obs_, true, stream_, env_steps_);
    return to_env_action(action_);
  }

  std::unique_ptr<agents::Agent> agent_;
  std::string algo_;
  agents::Settings settings_;
  agents::ExplorationState stream_, eval_stream_;
  agents::Action action_;
  agents::ScaledFeed feed_;
  std::int64_t env_steps_ = 0;  // transitions so far, held ones included: what the policy acts with
  std::unique_ptr<agents::Policy> policy_;
  std::vector<double> raw_obs_;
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
  const auto controller = with_residual(
      options, std::make_unique<AgentController>(
                   agents::make_agent({options.algo, spec.obs_dim, action_space(spec), settings, options.seed}),
                   options.algo, settings, options.seed));
  return run_episodes(options, *controller, on_episode);
}

}  // namespace tcrl::clients
