// DDPG and TC-DDPG (ALGORITHMS.md): a tanh actor scaled to the action box, a critic on
// [s, a], Gaussian or Ornstein-Uhlenbeck exploration per actor stream, uniform random
// warm-up. With TC, the critic loss adds the temporal-consistency term at (s', a~') in
// the same stacked pass, target actions are noisy, and the critic target is a hard copy
// gated by tc_eta (Polyak as an option).
#pragma once

#include <optional>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/replay_buffer.h"
#include "nn/adam.h"
#include "nn/mlp.h"

namespace tcrl::agents {

class DdpgAgent final : public Agent {
 public:
  // Throws ConfigError on an invalid config or action space.
  DdpgAgent(const DdpgConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  DdpgAgent(const TcDdpgConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);

  const std::string& algo() const override { return algo_; }
  int obs_dim() const override { return obs_dim_; }
  const ActionSpace& action_space() const override { return action_space_; }
  Action act(std::span<const float> obs, bool explore, ExplorationState& stream) override;
  void begin_episode(ExplorationState& stream) const override;
  void observe(const Transition& transition) override;
  std::int64_t gradient_steps_due() const override;
  void train_step() override;
  AgentStats stats() const override;

  const DdpgConfig& config() const { return config_; }
  // The critic's value of (obs, action), for tests and diagnostics.
  float q_value(std::span<const float> obs, std::span<const float> action);

 private:
  DdpgAgent(const DdpgConfig& config, std::optional<TcSettings> tc, int obs_dim,
            const ActionSpace& action, std::uint64_t seed);
  void check_obs(std::span<const float> obs) const;
  // actor output u in [-1, 1] -> action units
  void to_action_units(nn::MatrixRef u) const;
  float train_critic();  // returns L_TC (0 without TC)
  void train_actor();
  void update_targets(float tc_loss);

  std::string algo_;
  DdpgConfig config_;
  std::optional<TcSettings> tc_;
  int obs_dim_;
  int action_dim_;
  ActionSpace action_space_;
  Eigen::RowVectorXf center_;      // (high + low) / 2
  Eigen::RowVectorXf half_range_;  // (high - low) / 2
  nn::Rng rng_;
  nn::Mlp actor_;
  nn::Mlp critic_;
  nn::Mlp target_actor_;
  nn::Mlp target_critic_;
  nn::Adam actor_adam_;
  nn::Adam critic_adam_;
  ReplayBatch batch_;
  ReplayBuffer replay_;
  nn::Matrix critic_input_;   // 2n x (obs_dim + action_dim): [s, a] then [s', a~']
  nn::Matrix target_action_;  // n x action_dim
  nn::Matrix d_critic_;       // 2n x 1
  nn::Matrix d_actor_;        // n x action_dim
  nn::Vector error_;
  nn::Vector loss_grad_;
  AgentStats stats_;
};

}  // namespace tcrl::agents
