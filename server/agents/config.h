// One Config per algorithm, with defaults where the fields are declared.
// docs/ALGORITHMS.md says what each field does, why its default is what it is, and where
// tcrl departs from the paper; bench/RESULTS.md has the measurements behind the defaults.
// Every field is validated by validate() (config_fields.h) before an agent uses it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "nn/loss.h"

namespace tcrl::agents {

enum class TargetUpdate {
  hard,     // copy the online net every target_every gradient steps
  polyak,   // target <- tau * online + (1 - tau) * target after every gradient step
  episode,  // copy the online net after the gradient step that follows an episode end
};

enum class EpsilonSchedule {
  linear,       // eps_start to eps_end over eps_decay_steps env steps
  exponential,  // eps_start * eps_decay^env_steps, never below eps_end
};

enum class NoiseKind { gaussian, ornstein_uhlenbeck };

enum class ObsScaling {
  automatic,  // "auto": running if any observation of the warm-up is far from order 1, else none
  none,     // observations reach the nets as sent
  running,  // (x - mean) / std per signal, from the running mean and variance of what the session saw
  range,    // obs_low..obs_high mapped to [-1, 1] per signal
};

enum class RewardScaling {
  automatic,  // "auto": as fixed, and divided by the warm-up's root mean square reward when a warm-up
              // reward times reward_scale is far from order 1
  fixed,      // rewards times reward_scale
  warmup,     // rewards times reward_scale, divided by the warm-up's root mean square of that
};

// How a session turns raw plant signals into the inputs of the float32 learning core; the
// session applies it in double precision before acting and before learning, the same way
// for both (agents/online_learner.h, agents/input_scaler.h).
struct InputConfig {
  ObsScaling obs_scaling = ObsScaling::automatic;
  std::vector<double> obs_low;   // range: each signal's expected low and high, obs_dim values each
  std::vector<double> obs_high;
  float obs_clip = 10.0f;        // scaled observations are clipped to [-obs_clip, obs_clip]
  int obs_freeze_after = 0;      // running: the statistics stop changing after this many observations;
                                 // 0 = when the warm-up ends (learning_starts env steps)
  float reward_scale = 1.0f;     // rewards are multiplied by this before learning; reported returns stay raw
  RewardScaling reward_scaling = RewardScaling::automatic;
  // Not a setting: whether large unscaled inputs are worth a warning (they are for nets; a
  // linear model takes them as they are).
  bool warn_unscaled = true;
};

// The temporal-consistency term shared by TC-DQN and TC-DDPG.
struct TcSettings {
  float weight = 1.0f;        // lambda in L = L_TD + lambda * L_TC
  std::optional<float> eta;   // gate: a target update happens only when L_TC <= eta; none = always
};

struct DqnConfig {
  std::vector<int> hidden = {64, 64};  // ReLU hidden layer widths
  float lr = 1.5e-3f;                  // Adam learning rate
  int batch = 64;                      // transitions per gradient step
  float gamma = 0.995f;                // discount
  int replay_capacity = 50000;         // transitions kept
  int learning_starts = 1000;          // env steps before the first gradient step
  float updates_per_step = 1.0f;       // gradient steps per env step once learning
  float eps_start = 1.0f;              // epsilon-greedy schedule over env steps
  float eps_end = 0.05f;
  int eps_decay_steps = 5000;
  EpsilonSchedule eps_schedule = EpsilonSchedule::linear;
  float eps_decay = 0.999f;            // factor per env step when eps_schedule is exponential
  nn::LossKind loss = nn::LossKind::mse;  // the paper's; Huber is an option
  float huber_delta = 1.0f;
  TargetUpdate target_update = TargetUpdate::hard;
  int target_every = 100;              // gradient steps between hard copies
  float tau = 0.005f;                  // Polyak rate when target_update is polyak
  bool double_dqn = false;             // a' chosen by the online net, valued by the target
  float bc_weight = 0.0f;              // behaviour cloning (DQfD's large margin) toward the replay's actions; 0: off
  float bc_margin = 0.8f;              //   the margin by which the replay's action must lead the others
  float grad_clip = 10.0f;             // max global gradient L2 norm; 0 turns clipping off
  bool bootstrap_truncated = true;     // false: a time-limit end is stored as terminal
  InputConfig input;
};

// TC-DQN copies its target more often than DQN: the TC term keeps the online net
// consistent with the target, which is what lets frequent copies stay stable
// (bench/RESULTS.md compares both at both periods).
struct TcDqnConfig : DqnConfig {
  TcDqnConfig() { target_every = 30; }
  TcSettings tc;
};

struct DdpgConfig {
  std::vector<int> actor_hidden = {64, 64};
  std::vector<int> critic_hidden = {64, 64};  // the critic's input is [s, a]
  float actor_lr = 1e-3f;
  float critic_lr = 1e-3f;
  int batch = 100;
  float gamma = 0.99f;
  int replay_capacity = 100000;
  int learning_starts = 1000;          // uniform random actions before this many env steps
  float updates_per_step = 1.0f;
  NoiseKind noise = NoiseKind::gaussian;
  float noise_sigma = 0.1f;            // exploration noise, in half-ranges of the action box
  std::optional<float> noise_sigma_end;  // none: noise_sigma throughout; else reached linearly
  int noise_decay_steps = 10000;       //   over this many env steps
  float ou_theta = 0.15f;              // Ornstein-Uhlenbeck mean reversion
  float ou_dt = 0.01f;                 // Ornstein-Uhlenbeck time step
  float tau = 0.005f;                  // Polyak rate of the actor target (and critic if polyak)
  TargetUpdate critic_target = TargetUpdate::polyak;
  int target_every = 200;              // gradient steps between hard critic copies
  float target_noise = 0.0f;           // sigma of target-action noise, in half-ranges
  float target_noise_clip = 0.5f;      // clip of target-action noise, in half-ranges
  bool twin_critic = false;            // clipped double-Q: two critics, the smaller target value
  int policy_delay = 1;                // gradient steps per actor update (TD3's delayed actor: 2)
  float bc_weight = 0.0f;              // behaviour cloning (TD3+BC) toward the replay's actions; 0: off
  float grad_clip = 0.0f;              // max global gradient L2 norm; 0 turns clipping off
  bool bootstrap_truncated = true;     // false: a time-limit end is stored as terminal
  InputConfig input;
};

// TC-DDPG: the critic target is a gated hard copy (every 50 gradient steps) and the
// target action is noisy (docs/ALGORITHMS.md, eqs. 3 and 5), so those defaults differ from DDPG's.
struct TcDdpgConfig : DdpgConfig {
  TcDdpgConfig() {
    critic_target = TargetUpdate::hard;
    target_every = 50;
    target_noise = 0.2f;
  }
  TcSettings tc;
};

// Hybrid sessions (the paper's Pseudo-Code 1): a DQN head over the discrete part of the
// action and a DDPG head over its box, fed by one observation and one reward and trained
// from the same transitions. Each head keeps its own config (flags and wire settings carry
// the prefixes dqn_ and ddpg_); with condition_on_discrete the DDPG actor and critic also
// see the discrete choice, one-hot (docs/ALGORITHMS.md). The input scaling is shared.
template <class DiscreteHead, class ContinuousHead>
struct HybridConfigOf {
  DiscreteHead discrete;
  ContinuousHead continuous;
  bool condition_on_discrete = true;
  // The DQN head's greedy choice at s', which the conditioned DDPG head's targets take, is
  // read from the DQN head at each gradient step instead of kept from when the transition
  // was stored.
  bool relabel_next_choice = false;
  InputConfig input;
};
using HybridConfig = HybridConfigOf<DqnConfig, DdpgConfig>;
using TcHybridConfig = HybridConfigOf<TcDqnConfig, TcDdpgConfig>;  // TC in both heads

// MPC with a learned plant model (docs/ALGORITHMS.md, "Model-predictive control with a
// learned model"): a linear model of the next observation and the reward, learned by
// recursive least squares from each transition (agents/plant_model.h), and a cross-entropy
// planner over action sequences (agents/planner.h). Observations reach it as sent
// (obs_scaling none): its forecast and its comfort bands are in the plant's own units.
struct MpcConfig {
  MpcConfig() {
    input.obs_scaling = ObsScaling::none;
    input.reward_scaling = RewardScaling::fixed;
    input.warn_unscaled = false;
  }
  int horizon = 24;                // steps planned ahead
  int samples = 128;               // action sequences per planner iteration
  int iterations = 4;              // planner iterations per action
  int elites = 16;                 // the best sequences each refit uses
  float plan_sigma = 0.5f;         // the first iteration's spread, in half-ranges of the box
  int block = 1;                   // steps each planned action is held (move blocking)
  int refine_sweeps = 0;           // sweeps of block-wise local search on the best sequence after sampling
  int value_states = 0;            // states of the fitted-value plan among the candidates (0: none)
  int value_levels = 3;            // its action grid's values per continuous dimension
  int model_order = 3;             // the model's products: 2 pairs, 3 also the triples and the action's cubes
  float forgetting = 1.0f;         // the model's per-transition forgetting factor (1: least squares)
  float model_prior = 1e4f;        // its initial covariance scale
  std::vector<double> tariffs;     // observation indices whose products with the features the model also has
  std::vector<double> exogenous;   // observation indices a forecast gives; the plan holds them without one
  std::vector<double> comfort_bands;  // groups of (index, low, high, price): the reward's known comfort part
  // groups of (index, schedule, low, high, low_off, high_off, price): a band that follows a schedule component
  std::vector<double> scheduled_comfort_bands;
  float comfort_margin = 0.0f;     // the planner prices each band narrowed by this on both sides (a back-off)
  int learning_starts = 48;        // uniform random actions (identification) before this many env steps
  float explore_probability = 0.0f;   // then: a step's action is a uniform random one with this probability
  InputConfig input;
};

// The hybrid's heads as its settings name them: "dqn_lr" is the DQN head's lr.
struct HybridHead {
  const char* prefix;
  const char* label;  // in help texts
};
inline constexpr HybridHead kDiscreteHead{"dqn_", "DQN head"};
inline constexpr HybridHead kContinuousHead{"ddpg_", "DDPG head"};

// The head's own name of a hybrid setting (dqn_lr: lr), or none when name is not the head's.
inline std::optional<std::string> head_setting(const HybridHead& head, const std::string& name) {
  const std::string prefix = head.prefix;
  if (name.rfind(prefix, 0) != 0) return std::nullopt;
  return name.substr(prefix.size());
}

}  // namespace tcrl::agents
