// DQN and TC-DQN (ALGORITHMS.md): epsilon-greedy acting, Huber or MSE TD loss, hard or
// Polyak target, optional double DQN, and with TC the temporal-consistency term computed
// in the same stacked forward/backward pass as the TD term, plus the eta-gated target update.
#pragma once

#include <optional>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/replay_buffer.h"
#include "nn/adam.h"
#include "nn/mlp.h"

namespace tcrl::agents {

class DqnAgent final : public Agent {
 public:
  // Plain DQN. Throws ConfigError on an invalid config or action space.
  DqnAgent(const DqnConfig& config, int obs_dim, int n_actions, std::uint64_t seed);
  // TC-DQN.
  DqnAgent(const TcDqnConfig& config, int obs_dim, int n_actions, std::uint64_t seed);

  const std::string& algo() const override { return algo_; }
  int obs_dim() const override { return obs_dim_; }
  const ActionSpace& action_space() const override { return action_space_; }
  Action act(std::span<const float> obs, bool explore, ExplorationState& stream) override;
  void begin_episode(ExplorationState&) const override {}
  void observe(const Transition& transition) override;
  std::int64_t gradient_steps_due() const override;
  void train_step() override;
  AgentStats stats() const override;

  float epsilon() const;
  const DqnConfig& config() const { return config_; }
  // Greedy Q-values for one observation (for tests and diagnostics).
  nn::Vector q_values(std::span<const float> obs);

 private:
  DqnAgent(const DqnConfig& config, std::optional<TcSettings> tc, int obs_dim, int n_actions,
           std::uint64_t seed);
  void update_target(float tc_loss);

  std::string algo_;
  DqnConfig config_;
  std::optional<TcSettings> tc_;
  int obs_dim_;
  ActionSpace action_space_;
  nn::Rng rng_;
  nn::Mlp online_;
  nn::Mlp target_;
  nn::Adam adam_;
  ReplayBuffer replay_;
  ReplayBatch batch_;
  nn::Matrix d_q_;          // dL/dQ for the stacked rows
  nn::Vector error_;        // Q(s, a) - y
  nn::Vector loss_grad_;    // dL_TD/dQ(s, a)
  AgentStats stats_;
};

}  // namespace tcrl::agents
