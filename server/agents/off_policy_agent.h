// What DQN and DDPG do alike as off-policy learners, written once: the replay buffer and
// its terminal rule, the update-to-data schedule and the learning switch, the counters
// (AgentStats), configure's plan-then-adopt, and the checkpoint layout around a head's own
// state. A head (DqnAgent, DdpgAgent) brings its nets, loss, target rule and exploration
// through the hooks at the bottom. Its algorithm name comes from the registry
// (agents/agent_factory.cpp), as every agent's does.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "agents/agent.h"
#include "agents/learning_state.h"
#include "agents/reconfiguration.h"
#include "agents/replay_buffer.h"
#include "agents/update_schedule.h"

namespace tcrl::agents {

template <class Config>
class OffPolicyAgent : public Agent {
 public:
  const std::string& algo() const final { return algo_; }
  int obs_dim() const final { return obs_dim_; }
  const ActionSpace& action_space() const final { return action_space_; }
  const InputConfig& input_config() const final { return config_.input; }
  int learning_starts() const final { return config_.learning_starts; }

  // Stores the transition, terminal when the episode terminated or was truncated without
  // bootstrap_truncated, and counts one env step. Throws std::invalid_argument on an action
  // outside the space.
  void observe(const Transition& t) final {
    check_action(t.action);
    const bool terminal = t.terminated || (t.truncated && !config_.bootstrap_truncated);
    if (action_space_.has_discrete()) {
      replay_.add(t.obs, t.action.discrete, {}, t.reward, t.next_obs, terminal, t.truncated);
    } else {
      replay_.add(t.obs, -1, t.action.continuous, t.reward, t.next_obs, terminal, t.truncated);
    }
    if (t.terminated || t.truncated) episode_ended();
    ++stats_.env_steps;
  }

  std::int64_t gradient_steps_due() const final {
    return schedule_.owed(stats_.env_steps, config_.learning_starts, config_.batch, config_.updates_per_step,
                          stats_.gradient_steps);
  }

  void set_learning(bool on) final { schedule_.set_learning(on, stats_.env_steps, stats_.gradient_steps); }
  void owe_gradient_steps(std::int64_t steps) final { schedule_.credit(steps); }

  Settings reconfigure(const Settings& changes, std::int64_t env_steps) final {
    auto next = plan(changes, env_steps);
    adopt(next, env_steps);
    return next.applied;
  }
  // reconfigure() in two halves, for a hybrid agent's heads: work out (throws ConfigError,
  // changing nothing), then apply.
  Reconfiguration<Config> plan(const Settings& changes, std::int64_t env_steps) const {
    return plan_reconfiguration(config_, changes, algo_, exploration_start_key(), exploration_start(env_steps));
  }
  void adopt(const Reconfiguration<Config>& plan, std::int64_t env_steps) {
    adopt_learning_rates(plan.config);
    if (plan.config.updates_per_step != config_.updates_per_step) {
      schedule_.restart(stats_.env_steps, stats_.gradient_steps, gradient_steps_due());
    }
    config_ = plan.config;
    if (plan.exploration) restart_exploration(env_steps);
  }

  AgentStats stats() const final {
    AgentStats s = stats_;
    add_exploration_stats(s);
    s.replay_size = replay_.size();
    s.learning = schedule_.learning();
    s.gradient_steps_owed = gradient_steps_due();
    return s;
  }

  // The head's state, then the replay buffer and counters, then the live settings' state.
  void save_state(nn::StateWriter& out) const final {
    save_head(out);
    save_learning_state(out, replay_, stats_);
    save_live_state(out, schedule_, exploration_from());
  }
  void load_state(nn::StateReader& in) final {
    load_head(in);
    load_learning_state(in, replay_, action_space_.has_discrete() ? action_space_.n : 0, stats_);
    restart_exploration(load_live_state(in, schedule_));
  }

  // The mini-batch of the last gradient step, for tests and diagnostics.
  const ReplayBatch& last_batch() const { return batch_; }

 protected:
  // config is validated by the caller. The replay keeps a discrete action when the space
  // has one, else its box.
  OffPolicyAgent(std::string algo, const Config& config, int obs_dim, const ActionSpace& action)
      : algo_(std::move(algo)),
        config_(config),
        obs_dim_(obs_dim),
        action_space_(action),
        replay_(config.replay_capacity, obs_dim, action.has_discrete(),
                action.has_discrete() ? 0 : action.continuous_dim()) {}

  const std::string algo_;
  Config config_;
  const int obs_dim_;
  const ActionSpace action_space_;
  ReplayBuffer replay_;
  ReplayBatch batch_;
  UpdateSchedule schedule_;
  AgentStats stats_;

 private:
  // The head's hooks.
  virtual void check_action(const Action& action) const = 0;  // std::invalid_argument
  virtual void episode_ended() = 0;                            // for an episode target rule
  virtual const char* exploration_start_key() const = 0;       // eps_start, noise_sigma
  virtual float exploration_start(std::int64_t env_steps) const = 0;  // its current value
  virtual void restart_exploration(std::int64_t from_env_steps) = 0;  // with config_'s schedule
  virtual std::int64_t exploration_from() const = 0;           // the env step it started at
  virtual void adopt_learning_rates(const Config& next) = 0;
  virtual void add_exploration_stats(AgentStats& stats) const = 0;
  // Nets, optimisers, training generators and target rule.
  virtual void save_head(nn::StateWriter& out) const = 0;
  virtual void load_head(nn::StateReader& in) = 0;
};

}  // namespace tcrl::agents
