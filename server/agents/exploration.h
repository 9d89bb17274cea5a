// Exploration: the part of a policy that departs from the greedy action. Epsilon-greedy
// for a Q-network; Gaussian or Ornstein-Uhlenbeck noise, and uniform actions during the
// warm-up, for an actor. Each holds its settings only: the policy passes its generator
// and, for OU noise, the actor stream's state. Agents use them to report the exploration
// in stats.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/action.h"
#include "agents/action_box.h"
#include "agents/config.h"
#include "nn/matrix.h"
#include "nn/rng.h"

namespace tcrl::agents {

// Exploration state of one actor stream (one env process): the Ornstein-Uhlenbeck
// position for DDPG agents. Reset it at each episode start with begin_episode().
struct ExplorationState {
  std::vector<float> ou_noise;
};

class EpsilonGreedy {
 public:
  EpsilonGreedy(const DqnConfig& config, int n_actions);
  // Epsilon after env_steps transitions (linear or exponential decay).
  float epsilon(std::int64_t env_steps) const;
  // With explore, a uniform action with probability eps; otherwise greedy().
  int choose(const nn::ConstMatrixMap& q, Eigen::Index row, bool explore, float eps, nn::Rng& rng) const;
  // The index of the largest Q-value in the row (the first on a tie).
  static int greedy(const nn::ConstMatrixMap& q, Eigen::Index row);

 private:
  EpsilonSchedule schedule_;
  float start_, end_, decay_;
  int decay_steps_;
  int n_actions_;
};

class BoxNoise {
 public:
  BoxNoise(const DdpgConfig& config, const ActionSpace& space);
  // Exploring before learning_starts env steps: actions are uniform in the box.
  bool warming_up(std::int64_t env_steps) const { return env_steps < learning_starts_; }
  Action uniform_action(nn::Rng& rng) const;
  void begin_episode(ExplorationState& stream) const;
  // Exploration sigma in action units, per dimension.
  float scale(int dim) const { return sigma_ * box_.half_range[dim]; }
  // Adds noise to each dimension of action: Gaussian, or the stream's OU step when the
  // noise is OU and a stream is given (none: rows that explore independently). Noise that
  // overflowed is left out. The caller clips to the box.
  void perturb(std::vector<float>& action, nn::Rng& rng, ExplorationState* stream) const;

 private:
  ActionBox box_;
  NoiseKind kind_;
  float sigma_, ou_theta_, ou_dt_;
  int learning_starts_;
};

}  // namespace tcrl::agents
