// DQN and TC-DQN agents (docs/ALGORITHMS.md): an epsilon-greedy policy, replay, the loss of
// dqn_loss.h, gradient clipping, Adam, and the hard, per-episode or Polyak target update,
// gated by tc_eta for TC-DQN (a refused update is counted in stats). Randomness comes from
// the streams of random_streams.h.
#pragma once

#include <optional>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/dqn_loss.h"
#include "agents/reconfiguration.h"
#include "agents/replay_buffer.h"
#include "agents/target_update.h"
#include "agents/update_schedule.h"
#include "nn/adam.h"
#include "nn/mlp.h"

namespace tcrl::agents {

class DqnAgent final : public Agent {
 public:
  // Plain DQN. Throws ConfigError on an invalid config or action space.
  DqnAgent(const DqnConfig& config, int obs_dim, int n_actions, std::uint64_t seed);
  // TC-DQN.
  DqnAgent(const TcDqnConfig& config, int obs_dim, int n_actions, std::uint64_t seed);
  // What such an agent allocates, and the policy a session acts from, from the net specs
  // the constructor builds.
  static double memory_bytes(const DqnConfig& config, int obs_dim, int n_actions);

  const std::string& algo() const override { return algo_; }
  int obs_dim() const override { return obs_dim_; }
  const ActionSpace& action_space() const override { return action_space_; }
  const InputConfig& input_config() const override { return config_.input; }
  int learning_starts() const override { return config_.learning_starts; }
  std::unique_ptr<Policy> make_policy(std::uint64_t seed) const override;
  void publish(Policy& policy) const override;
  void observe(const Transition& transition) override;
  std::int64_t gradient_steps_due() const override;
  Settings reconfigure(const Settings& changes, std::int64_t env_steps) override;
  void set_learning(bool on) override;
  void train_step() override;
  AgentStats stats() const override;
  bool nets_finite() const override;
  void save_state(nn::StateWriter& out) const override;
  void load_state(nn::StateReader& in) override;

  float epsilon() const { return exploration_.epsilon(stats_.env_steps); }
  // reconfigure() in two halves, for a hybrid agent's heads: work out (throws ConfigError,
  // changing nothing), then apply.
  Reconfiguration<DqnConfig> plan(const Settings& changes, std::int64_t env_steps) const;
  void adopt(const Reconfiguration<DqnConfig>& plan, std::int64_t env_steps);
  // The online Q-net's argmax for one observation (a hybrid agent's choice at s').
  int greedy_action(std::span<const float> obs);
  // The greedy action of each row of obs (obs_dim columns, any number of rows).
  void greedy_actions(const nn::ConstMatrixRef& obs, std::vector<int>& out);
  // The mini-batch of the last gradient step, for tests and diagnostics.
  const ReplayBatch& last_batch() const { return batch_; }
  // The nets, for tests and diagnostics.
  const nn::Mlp& online_net() const { return online_; }
  const nn::Mlp& target_net() const { return target_; }

 private:
  DqnAgent(const DqnConfig& config, std::optional<TcSettings> tc, int obs_dim, int n_actions,
           std::uint64_t seed);

  std::string algo_;
  DqnConfig config_;
  std::optional<TcSettings> tc_;
  int obs_dim_;
  ActionSpace action_space_;
  nn::Rng init_rng_;    // draws the initial weights only
  nn::Rng replay_rng_;  // mini-batch sampling
  nn::Mlp online_;
  nn::Mlp target_;
  nn::Adam adam_;
  EpsilonGreedy exploration_;  // its settings, for stats: acting is the policy's
  ReplayBuffer replay_;
  ReplayBatch batch_;
  DqnLoss loss_;
  DqnLossSettings loss_settings_;
  TargetUpdater target_updater_;
  UpdateSchedule schedule_;
  AgentStats stats_;
};

}  // namespace tcrl::agents
