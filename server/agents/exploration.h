// Exploration: the part of a policy that departs from the greedy action. Epsilon-greedy
// for a Q-network; Gaussian or Ornstein-Uhlenbeck noise, and uniform actions during the
// warm-up, for an actor. Each holds its settings only: the policy passes its generator
// and, for OU noise, the actor stream's process. Agents use them to report the exploration
// in stats.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "agents/acting.h"
#include "agents/action.h"
#include "agents/action_box.h"
#include "agents/config.h"
#include "nn/matrix.h"
#include "nn/rng.h"

namespace tcrl::agents {

// One actor stream's Ornstein-Uhlenbeck process (one env process): its position in each
// action dimension. A DDPG policy makes one per stream; BoxNoise::reset() puts it back to
// rest at each episode start.
struct OuNoise final : ActorState {
  std::vector<float> position;
};

// Both schedules run over env steps counted from from_env_steps: 0 for a new session, the
// env step of the change when a live session's exploration is reconfigured.
class EpsilonGreedy {
 public:
  EpsilonGreedy(const DqnConfig& config, int n_actions, std::int64_t from_env_steps = 0);
  // Epsilon after env_steps transitions (linear or exponential decay).
  float epsilon(std::int64_t env_steps) const;
  std::int64_t from_env_steps() const { return from_; }
  // With explore, a uniform action with probability eps; otherwise greedy().
  int choose(const nn::ConstMatrixMap& q, Eigen::Index row, bool explore, float eps, nn::Rng& rng) const;
  // The index of the largest Q-value in the row (the first on a tie).
  static int greedy(const nn::ConstMatrixMap& q, Eigen::Index row);

 private:
  EpsilonSchedule schedule_;
  float start_, end_, decay_;
  int decay_steps_;
  int n_actions_;
  std::int64_t from_;
};

class BoxNoise {
 public:
  BoxNoise(const DdpgConfig& config, const ActionSpace& space, std::int64_t from_env_steps = 0);
  // Exploring before learning_starts env steps: actions are uniform in the box.
  bool warming_up(std::int64_t env_steps) const { return env_steps < learning_starts_; }
  Action uniform_action(nn::Rng& rng) const;
  void reset(OuNoise& stream) const;
  // Exploration sigma after env_steps transitions, in half-ranges: noise_sigma, moving
  // linearly to noise_sigma_end over noise_decay_steps when an end is set.
  float sigma(std::int64_t env_steps) const;
  // The same in action units, for one dimension.
  float scale(int dim, std::int64_t env_steps) const { return sigma(env_steps) * box_.half_range[dim]; }
  std::int64_t from_env_steps() const { return from_; }
  // Adds noise of sigma(env_steps) to each dimension of action: Gaussian, or the stream's
  // OU step when the noise is OU and a stream is given (none: rows that explore
  // independently). Noise that overflowed is left out. The caller clips to the box.
  void perturb(std::vector<float>& action, std::int64_t env_steps, nn::Rng& rng, OuNoise* stream) const;

 private:
  ActionBox box_;
  NoiseKind kind_;
  float sigma_, ou_theta_, ou_dt_;
  std::optional<float> sigma_end_;
  int decay_steps_;
  int learning_starts_;
  std::int64_t from_;
};

}  // namespace tcrl::agents
