// Hybrid and TC-hybrid agents (the paper's Pseudo-Code 1, docs/ALGORITHMS.md): a DQN head
// chooses the discrete part of the action (a set-point), a DDPG head the box part (valve
// and chiller settings), from one observation and one reward. Both learn every transition,
// each with its own replay buffer, nets, optimiser and target rule; TC-hybrid uses TC-DQN
// and TC-DDPG heads. With condition_on_discrete the DDPG head's input is the observation
// followed by the discrete choice one-hot: when acting, the choice just made; in a stored
// transition, the choice taken at s and the DQN head's greedy choice at s'.
#pragma once

#include <memory>

#include "agents/agent.h"
#include "agents/config.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"

namespace tcrl::agents {

class HybridAgent final : public Agent {
 public:
  // algo names it (the registry's name; its heads' messages name it too). Throws
  // ConfigError on an invalid config or a space without both parts.
  HybridAgent(std::string algo, const HybridConfig& config, int obs_dim, const ActionSpace& action, std::uint64_t seed);
  HybridAgent(std::string algo, const TcHybridConfig& config, int obs_dim, const ActionSpace& action,
              std::uint64_t seed);
  HybridAgent(const HybridAgent&) = delete;  // the DDPG head's relabel hook points at this one
  HybridAgent& operator=(const HybridAgent&) = delete;
  template <class Config>
  static double memory_bytes(const Config& config, int obs_dim, const ActionSpace& action) {
    return DqnAgent::memory_bytes(config.discrete, obs_dim, ActionSpace::discrete(action.n)) +
           DdpgAgent::memory_bytes(config.continuous, continuous_obs_dim(config.condition_on_discrete, obs_dim, action),
                                   box_of(action));
  }
  // A gradient step trains both heads.
  template <class Config>
  static double step_flops(const Config& config, int obs_dim, const ActionSpace& action) {
    return DqnAgent::step_flops(config.discrete, obs_dim, ActionSpace::discrete(action.n)) +
           DdpgAgent::step_flops(config.continuous, continuous_obs_dim(config.condition_on_discrete, obs_dim, action),
                                 box_of(action));
  }

  const std::string& algo() const override { return algo_; }
  int obs_dim() const override { return obs_dim_; }
  const ActionSpace& action_space() const override { return space_; }
  const InputConfig& input_config() const override { return input_; }
  int learning_starts() const override;
  std::unique_ptr<Policy> make_policy(std::uint64_t seed) const override;
  void publish(Policy& policy) const override;
  void adopt_acting_nets(const Policy& policy) override;
  void owe_gradient_steps(std::int64_t steps) override;
  void observe(const Transition& transition) override;
  std::int64_t gradient_steps_due() const override;
  // Settings go to the head their prefix names (dqn_, ddpg_); learning switches both.
  Settings reconfigure(const Settings& changes, std::int64_t env_steps) override;
  void set_learning(bool on) override;
  void train_step() override;
  AgentStats stats() const override;
  bool nets_finite() const override;
  void save_state(nn::StateWriter& out) const override;
  void load_state(nn::StateReader& in) override;

  static int continuous_obs_dim(bool condition, int obs_dim, const ActionSpace& action) {
    return obs_dim + (condition ? action.n : 0);
  }
  static ActionSpace box_of(const ActionSpace& action) { return ActionSpace::box(action.low, action.high); }

 private:
  template <class Config>
  HybridAgent(const Config& config, std::string algo, int obs_dim, const ActionSpace& action, std::uint64_t seed);

  std::string algo_;
  int obs_dim_;
  ActionSpace space_;
  InputConfig input_;
  bool condition_;
  std::unique_ptr<DqnAgent> discrete_;
  std::unique_ptr<DdpgAgent> continuous_;
  std::vector<float> c_obs_, c_next_obs_;  // the DDPG head's inputs
  std::vector<int> next_choices_;          // relabel()'s
  // relabel_next_choice: the one-hot of the DQN head's greedy choice at each row's s'.
  void relabel(Eigen::Map<nn::Matrix> next);
};

}  // namespace tcrl::agents
