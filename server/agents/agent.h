// The interface every learning agent offers to trainers and to the server: learning only.
// Acting is a Policy's (agents/policy.h): the agent makes one and publishes its current
// acting weights into it after it trains. A hybrid agent (a DQN head and a DDPG head over
// one state and one reward) implements it with an Action that carries both parts.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agents/action.h"
#include "agents/config.h"
#include "agents/policy.h"
#include "agents/settings.h"

namespace tcrl::agents {

// One environment transition as the agent stores it.
struct Transition {
  std::span<const float> obs;
  const Action& action;
  float reward;
  std::span<const float> next_obs;
  bool terminated;  // the episode ended inside the MDP: no bootstrap from next_obs
  bool truncated;   // a time limit ended the episode: next_obs still bootstraps
  std::uint32_t stream = 0;  // whose (agents/scaled_feed.h, RawTransition); today's agents ignore it
};

struct AgentStats {
  std::int64_t env_steps = 0;               // transitions observed
  std::int64_t gradient_steps = 0;
  std::int64_t gradient_steps_owed = 0;     // due now (the update ratio's and offline passes' not yet run)
  std::int64_t target_updates = 0;          // target updates performed
  std::int64_t skipped_target_updates = 0;  // target updates the TC gate refused
  std::int64_t nonfinite_steps = 0;         // gradient steps dropped: the loss or a gradient overflowed to inf/NaN
  float last_td_loss = 0.0f;                // TD (critic) loss of the last gradient step
  float last_tc_loss = 0.0f;                // TC loss of the last gradient step (0 without TC)
  std::int64_t replay_size = 0;             // transitions the replay buffer holds (not checkpointed: it is the buffer's)
  std::optional<float> epsilon;             // DQN: current exploration epsilon
  std::optional<float> noise_scale;         // DDPG: exploration sigma in action units (dim 0)
  std::vector<float> noise_scales;          // DDPG: the same for each box dimension
  bool learning = true;                     // false: learning is switched off (configure)
  // mpc: the plant model's one-step root-mean-square error per observation component, then
  // the reward's learned part, each measured before the model learned that transition.
  std::vector<double> model_rmse;
  // mpc: the model's open-loop error over model_horizon steps (agents/model_horizon_error.h),
  // per observation component and then for the learned reward's sum, over
  // model_horizon_windows windows; empty before the first.
  std::vector<double> model_horizon_rmse;
  int model_horizon = 0;
  std::int64_t model_horizon_windows = 0;
};

class Agent {
 public:
  virtual ~Agent() = default;

  virtual const std::string& algo() const = 0;
  virtual int obs_dim() const = 0;
  virtual const ActionSpace& action_space() const = 0;
  // How the session scales raw inputs before they reach this agent (part of its config).
  virtual const InputConfig& input_config() const = 0;
  // Env steps before the first gradient step (a hybrid: the earlier of its heads'): the
  // session's input warm-up (agents/scaled_feed.h).
  virtual int learning_starts() const = 0;

  // A policy with the algorithm's exploration, its own generator (seeded by seed) and a copy
  // of the current acting net, for acting on another thread than the one that trains.
  virtual std::unique_ptr<Policy> make_policy(std::uint64_t seed) const = 0;

  // Copies the current acting weights into a policy made by make_policy(): after a
  // gradient step, the policy acts on what the agent has learned.
  virtual void publish(Policy& policy) const = 0;
  // The reverse, for a rollback to a kept policy: the agent's acting nets and their targets
  // take the weights of policy (one made by make_policy, or a copy of one); the other nets
  // (a DDPG critic) and the Adam moments stay as they are.
  virtual void adopt_acting_nets(const Policy& policy) = 0;

  // Stores a transition and counts one env step. Throws std::invalid_argument on wrong sizes.
  virtual void observe(const Transition& transition) = 0;

  // Gradient steps owed by the update-to-data ratio given the env steps so far.
  virtual std::int64_t gradient_steps_due() const = 0;

  // The configure op: sets the live settings in changes (agents/live_settings.h) and keeps
  // every other; returns the settings as applied. Changing any exploration setting restarts
  // that schedule at env_steps (the count the policy acts with), starting from the current
  // epsilon or noise scale unless changes gives eps_start or noise_sigma. A new
  // updates_per_step counts from the env steps observed so far, keeping what is owed.
  // Throws ConfigError, changing nothing, on a bad value or a setting that is not live.
  // Publish afterwards: the policy's exploration changes with the agent's.
  virtual Settings reconfigure(const Settings& changes, std::int64_t env_steps) = 0;
  // Off: transitions are still stored and counted, but no gradient steps are owed. Back on:
  // the update ratio counts from then, owing nothing for the time off.
  virtual void set_learning(bool on) = 0;

  // Offline passes over the replay buffer: steps more gradient steps owed now (each hybrid
  // head's), on top of the update-to-data ratio's; train_due() or a learner runs them.
  // Nothing while learning is off.
  virtual void owe_gradient_steps(std::int64_t steps) = 0;
  // Why offline passes do not apply to this agent, when they do not (an agent without a
  // replay buffer); the offline op refuses with it.
  virtual std::optional<std::string> offline_refusal() const { return std::nullopt; }

  // One gradient step (and the target update it triggers). Throws std::logic_error
  // when the replay buffer is empty.
  virtual void train_step() = 0;

  virtual AgentStats stats() const = 0;

  // False once any net holds inf or NaN. Gradient steps never apply a non-finite loss or
  // gradient, but an update of finite, huge gradients can still overflow a weight.
  virtual bool nets_finite() const = 0;

  // Everything learning needs to go on where it stopped: nets, Adam moments and step
  // counters, replay contents, generators and counters. load_state() throws
  // std::runtime_error when the state does not fit this agent (another config or space);
  // the agent is then unusable and should be dropped.
  virtual void save_state(nn::StateWriter& out) const = 0;
  virtual void load_state(nn::StateReader& in) = 0;

  // Runs every owed gradient step; returns how many ran.
  std::int64_t train_due() {
    std::int64_t n = 0;
    for (std::int64_t due = gradient_steps_due(); n < due; ++n) train_step();
    return n;
  }
};

}  // namespace tcrl::agents
