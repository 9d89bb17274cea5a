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
#include <string>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/action_box.h"
#include "agents/ddpg_loss.h"
#include "agents/off_policy_agent.h"
#include "agents/target_update.h"
#include "nn/adam.h"
#include "nn/mlp.h"

namespace tcrl::agents {

class DdpgAgent final : public OffPolicyAgent<DdpgConfig> {
 public:
  // algo names it (the registry's name: "ddpg"; "tc-ddpg" with a TcDdpgConfig). Throws
  // ConfigError on an invalid config or an action space that is not a box.
  DdpgAgent(std::string algo, const DdpgConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  DdpgAgent(std::string algo, const TcDdpgConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  ~DdpgAgent() override;
  // What such an agent allocates, and the policy a session acts from, from the net specs
  // the constructor builds.
  static double memory_bytes(const DdpgConfig& config, int obs_dim, const ActionSpace& action);
  // About how many FLOPs one gradient step takes: the matrix products of its passes.
  static double step_flops(const DdpgConfig& config, int obs_dim, const ActionSpace& action);

  std::unique_ptr<Policy> make_policy(std::uint64_t seed) const override;
  void publish(Policy& policy) const override;
  void adopt_acting_nets(const Policy& policy) override;
  void train_step() override;
  bool nets_finite() const override;

  // Called at each gradient step with the sampled batch's next observations (one row each,
  // writable) before the targets are computed: a hybrid agent rewrites the part of them
  // that is the DQN head's choice.
  using NextInputHook = std::function<void(Eigen::Map<nn::Matrix> next_obs)>;
  void set_next_input_hook(NextInputHook hook) { next_input_hook_ = std::move(hook); }

 private:
  DdpgAgent(std::string algo, const DdpgConfig& config, std::optional<TcSettings> tc, int obs_dim,
            const ActionSpace& action, std::uint64_t seed);
  // a~' = clip(mu^-(s') + clip(N')) into target_action_, N' per sample (none for DDPG)
  void compute_target_actions();
  // Clips critic's gradient and takes its Adam step; whether Adam applied it.
  bool step_critic(nn::Mlp& critic, nn::Adam& adam);

  void check_action(const Action& action) const override;
  void episode_ended() override { critic_target_updater_.episode_ended(); }
  const char* exploration_start_key() const override { return "noise_sigma"; }
  float exploration_start(std::int64_t env_steps) const override { return exploration_.sigma(env_steps); }
  void restart_exploration(std::int64_t from_env_steps) override;
  std::int64_t exploration_from() const override { return exploration_.from_env_steps(); }
  void adopt_learning_rates(const DdpgConfig& next) override;
  void add_exploration_stats(AgentStats& stats) const override;
  void save_head(nn::StateWriter& out) const override;
  void load_head(nn::StateReader& in) override;

  NextInputHook next_input_hook_;
  std::optional<TcSettings> tc_;
  int action_dim_;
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
  nn::Matrix target_action_;  // n x action_dim
  DdpgLoss loss_;
  TargetUpdater critic_target_updater_;
};

}  // namespace tcrl::agents
