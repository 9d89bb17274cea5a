// DQN and TC-DQN agents (docs/ALGORITHMS.md): an epsilon-greedy policy, replay, the loss of
// dqn_loss.h, gradient clipping, Adam, and the hard, per-episode or Polyak target update,
// gated by tc_eta for TC-DQN (a refused update is counted in stats). Randomness comes from
// the streams of random_streams.h.
#pragma once

#include <optional>
#include <string>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/dqn_loss.h"
#include "agents/off_policy_agent.h"
#include "agents/target_update.h"
#include "nn/adam.h"
#include "nn/mlp.h"

namespace tcrl::agents {

class DqnAgent final : public OffPolicyAgent<DqnConfig> {
 public:
  // algo names it (the registry's name: "dqn"; "tc-dqn" with a TcDqnConfig). Throws
  // ConfigError on an invalid config or an action space that is not discrete with n >= 2.
  DqnAgent(std::string algo, const DqnConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  DqnAgent(std::string algo, const TcDqnConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  // What such an agent allocates, and the policy a session acts from, from the net specs
  // the constructor builds.
  static double memory_bytes(const DqnConfig& config, int obs_dim, const ActionSpace& action);
  // About how many FLOPs one gradient step takes: the matrix products of its passes.
  static double step_flops(const DqnConfig& config, int obs_dim, const ActionSpace& action);

  std::unique_ptr<Policy> make_policy(std::uint64_t seed) const override;
  void publish(Policy& policy) const override;
  void adopt_acting_nets(const Policy& policy) override;
  void train_step() override;
  bool nets_finite() const override;

  float epsilon() const { return exploration_.epsilon(stats_.env_steps); }
  // The online Q-net's argmax for one observation (a hybrid agent's choice at s').
  int greedy_action(std::span<const float> obs);
  // The greedy action of each row of obs (obs_dim columns, any number of rows).
  void greedy_actions(const nn::ConstMatrixRef& obs, std::vector<int>& out);
  // The nets, for tests and diagnostics.
  const nn::Mlp& online_net() const { return online_; }
  const nn::Mlp& target_net() const { return target_; }

 private:
  DqnAgent(std::string algo, const DqnConfig& config, std::optional<TcSettings> tc, int obs_dim,
           const ActionSpace& action, std::uint64_t seed);

  void check_action(const Action& action) const override;
  void episode_ended() override { target_updater_.episode_ended(); }
  const char* exploration_start_key() const override { return "eps_start"; }
  float exploration_start(std::int64_t env_steps) const override { return exploration_.epsilon(env_steps); }
  void restart_exploration(std::int64_t from_env_steps) override;
  std::int64_t exploration_from() const override { return exploration_.from_env_steps(); }
  void adopt_learning_rates(const DqnConfig& next) override { adam_.set_lr(next.lr); }
  void add_exploration_stats(AgentStats& stats) const override { stats.epsilon = epsilon(); }
  void save_head(nn::StateWriter& out) const override;
  void load_head(nn::StateReader& in) override;

  std::optional<TcSettings> tc_;
  nn::Rng init_rng_;    // draws the initial weights only
  nn::Rng replay_rng_;  // mini-batch sampling
  nn::Mlp online_;
  nn::Mlp target_;
  nn::Adam adam_;
  EpsilonGreedy exploration_;  // its settings, for stats: acting is the policy's
  DqnLoss loss_;
  DqnLossSettings loss_settings_;
  TargetUpdater target_updater_;
};

}  // namespace tcrl::agents
