// DDPG and TC-DDPG agents (docs/ALGORITHMS.md): a tanh actor scaled to the action box, a
// critic on [s, a], Gaussian or Ornstein-Uhlenbeck exploration per actor stream, uniform
// random warm-up, the losses of ddpg_loss.h, Adam, a Polyak actor target, and a Polyak or
// hard critic target (TC-DDPG: a hard copy gated by tc_eta, refusals counted in stats);
// with twin_critic a second critic and target (clipped double-Q) that follow the first's
// target schedule; with policy_delay d > 1 the actor and its target learn on every d-th
// gradient step only (TD3's delayed policy updates).
// Randomness comes from the streams of random_streams.h.
#pragma once

#include <optional>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/action_box.h"
#include "agents/ddpg_loss.h"
#include "agents/reconfiguration.h"
#include "agents/replay_buffer.h"
#include "agents/target_update.h"
#include "agents/update_schedule.h"
#include "nn/adam.h"
#include "nn/mlp.h"

namespace tcrl::agents {

class DdpgAgent final : public Agent {
 public:
  // Throws ConfigError on an invalid config or action space.
  DdpgAgent(const DdpgConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  DdpgAgent(const TcDdpgConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  ~DdpgAgent() override;
  // What such an agent allocates, and the policy a session acts from, from the net specs
  // the constructor builds.
  static double memory_bytes(const DdpgConfig& config, int obs_dim, const ActionSpace& action);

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

  // reconfigure() in two halves, for a hybrid agent's heads: work out (throws ConfigError,
  // changing nothing), then apply.
  Reconfiguration<DdpgConfig> plan(const Settings& changes, std::int64_t env_steps) const;
  void adopt(const Reconfiguration<DdpgConfig>& plan, std::int64_t env_steps);
  // Called at each gradient step with the sampled batch's next observations (one row each,
  // writable) before the targets are computed: a hybrid agent rewrites the part of them
  // that is the DQN head's choice.
  using NextInputHook = std::function<void(Eigen::Map<nn::Matrix> next_obs)>;
  void set_next_input_hook(NextInputHook hook) { next_input_hook_ = std::move(hook); }
  // The mini-batch of the last gradient step, for tests and diagnostics.
  const ReplayBatch& last_batch() const { return batch_; }

 private:
  DdpgAgent(const DdpgConfig& config, std::optional<TcSettings> tc, int obs_dim,
            const ActionSpace& action, std::uint64_t seed);
  // a~' = clip(mu^-(s') + clip(N')) into target_action_, N' per sample (none for DDPG)
  void compute_target_actions();
  // Clips critic's gradient and takes its Adam step; whether Adam applied it.
  bool step_critic(nn::Mlp& critic, nn::Adam& adam);

  std::string algo_;
  NextInputHook next_input_hook_;
  DdpgConfig config_;
  std::optional<TcSettings> tc_;
  int obs_dim_;
  int action_dim_;
  ActionSpace action_space_;
  ActionBox box_;
  nn::Rng init_rng_;          // draws the initial weights only
  nn::Rng replay_rng_;        // mini-batch sampling
  nn::Rng target_noise_rng_;  // target-action noise
  nn::Mlp actor_;
  nn::Mlp critic_;
  nn::Mlp target_actor_;
  nn::Mlp target_critic_;
  nn::Adam actor_adam_;
  nn::Adam critic_adam_;
  struct TwinCritic;                   // twin_critic: the second critic, its target, its Adam
  std::unique_ptr<TwinCritic> twin_;
  BoxNoise exploration_;  // its settings, for stats: acting is the policy's
  ReplayBuffer replay_;
  ReplayBatch batch_;
  nn::Matrix target_action_;  // n x action_dim
  DdpgLoss loss_;
  TargetUpdater critic_target_updater_;
  UpdateSchedule schedule_;
  AgentStats stats_;
};

}  // namespace tcrl::agents
