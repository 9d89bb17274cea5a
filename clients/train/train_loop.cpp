#include "clients/train/train_loop.h"

#include "agents/agent_factory.h"
#include "clients/episode_runner.h"

namespace tcrl::clients {
namespace {

agents::ActionSpace action_space(const envs::EnvSpec& spec) {
  if (spec.n_actions > 0) return agents::ActionSpace::discrete(spec.n_actions);
  return agents::ActionSpace::box({spec.low.begin(), spec.low.end()}, {spec.high.begin(), spec.high.end()});
}

envs::EnvAction to_env_action(const agents::Action& a) {
  return {a.discrete, {a.continuous.begin(), a.continuous.end()}};
}

// An agent in this process: acts, observes each transition and trains what is due.
class AgentController final : public Controller {
 public:
  AgentController(std::unique_ptr<agents::Agent> agent, const std::string& algo,
                  const agents::Settings& settings)
      : agent_(std::move(agent)), algo_(algo), settings_(settings) {}

  envs::EnvAction begin_episode(const std::vector<double>& obs) override {
    obs_.assign(obs.begin(), obs.end());
    agent_->begin_episode(stream_);
    return choose();
  }

  std::optional<envs::EnvAction> step(const std::vector<double>& obs, double reward, bool terminated,
                                      bool truncated) override {
    next_obs_.assign(obs.begin(), obs.end());
    agent_->observe({obs_, action_, static_cast<float>(reward), next_obs_, terminated, truncated});
    agent_->train_due();
    if (terminated || truncated) return std::nullopt;
    std::swap(obs_, next_obs_);
    return choose();
  }

  envs::EnvAction greedy(const std::vector<double>& obs) override {
    const std::vector<float> o(obs.begin(), obs.end());
    return to_env_action(agent_->act(o, false, eval_stream_));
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
    action_ = agent_->act(obs_, true, stream_);
    return to_env_action(action_);
  }

  std::unique_ptr<agents::Agent> agent_;
  std::string algo_;
  agents::Settings settings_;
  agents::ExplorationState stream_, eval_stream_;
  agents::Action action_;
  std::vector<float> obs_, next_obs_;
};

}  // namespace

nlohmann::json train(const RunOptions& options, const agents::Settings& settings,
                     const EpisodeCallback& on_episode) {
  auto env = envs::make_environment(options.env);
  const envs::EnvSpec& spec = env->spec();
  AgentController controller(
      agents::make_agent({options.algo, spec.obs_dim, action_space(spec), settings, options.seed}),
      options.algo, settings);
  return run_episodes(options, controller, on_episode);
}

}  // namespace tcrl::clients
