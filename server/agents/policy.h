// A policy: what acting needs, apart from learning. It holds its own copy of the acting
// net (the Q-net or the actor) and its own random generator, so a server can act from a
// policy snapshot while a learner thread trains the agent's nets.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "agents/action.h"
#include "agents/action_box.h"
#include "agents/config.h"
#include "nn/mlp.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// Exploration state of one actor stream (one env process): the Ornstein-Uhlenbeck
// position for DDPG agents. Reset it at each episode start with begin_episode().
struct ExplorationState {
  std::vector<float> ou_noise;
};

class Policy {
 public:
  // Rows a batch forward pass takes at once; larger batches are split.
  static constexpr int kMaxBatch = 256;

  virtual ~Policy() = default;

  // One observation of obs_dim() values. With explore, the algorithm's exploration applies;
  // env_steps (transitions seen so far) drives epsilon decay and the random warm-up.
  // Throws std::invalid_argument on a wrong observation size.
  virtual Action act(std::span<const float> obs, bool explore, ExplorationState& stream,
                     std::int64_t env_steps) = 0;

  // One action per row of obs (rows of obs_dim() values). streams, when not empty, holds one
  // exploration state per row (row i explores with streams[i]: an OU process of its own);
  // empty streams mean independent rows, for which DDPG's OU noise is Gaussian. Throws
  // std::invalid_argument on a wrong row width or number of streams.
  std::vector<Action> act_batch(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                                std::span<ExplorationState> streams = {});

  virtual void begin_episode(ExplorationState& stream) const = 0;

  // The generators' state, for checkpoints (the nets are republished from the agent).
  virtual void save_rng(nn::StateWriter& out) const { out.rng(rng_); }
  virtual void load_rng(nn::StateReader& in) { in.rng(rng_); }

  // The acting net; agents copy their weights into it to publish a new snapshot.
  nn::Mlp& net() { return net_; }
  // Every net acting uses, in the order they run (a hybrid's Q-net, then its actor).
  virtual std::vector<const nn::Mlp*> acting_nets() const { return {&net_}; }
  int obs_dim() const { return net_.n_in(); }

 protected:
  Policy(const nn::MlpSpec& spec, std::uint64_t seed);
  void check_obs(std::span<const float> obs) const;
  // Actions for the rows of obs (at most kMaxBatch), appended to out; streams is empty or
  // has one state per row.
  virtual void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                        std::span<ExplorationState> streams, std::vector<Action>& out) = 0;

  nn::Rng rng_;
  nn::Mlp net_;
};

// Epsilon-greedy on a Q-network.
class DqnPolicy final : public Policy {
 public:
  DqnPolicy(const nn::MlpSpec& q_net, const DqnConfig& config, std::uint64_t seed);
  Action act(std::span<const float> obs, bool explore, ExplorationState& stream,
             std::int64_t env_steps) override;
  void begin_episode(ExplorationState&) const override {}
  float epsilon(std::int64_t env_steps) const;

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                std::span<ExplorationState> streams, std::vector<Action>& out) override;
  EpsilonSchedule eps_schedule_;
  float eps_start_, eps_end_, eps_decay_;
  int eps_decay_steps_;
  int n_actions_;
};

// A tanh actor scaled to the box, plus Gaussian or OU noise, and uniform random actions
// before learning_starts env steps.
class DdpgPolicy final : public Policy {
 public:
  DdpgPolicy(const nn::MlpSpec& actor, const DdpgConfig& config, const ActionSpace& space,
             std::uint64_t seed);
  Action act(std::span<const float> obs, bool explore, ExplorationState& stream,
             std::int64_t env_steps) override;
  void begin_episode(ExplorationState& stream) const override;
  // Exploration sigma in action units, per dimension.
  float noise_scale(int dim) const { return noise_sigma_ * box_.half_range[dim]; }

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                std::span<ExplorationState> streams, std::vector<Action>& out) override;
  Action random_action();
  // The action for output row u of the actor, with noise from stream when explore.
  Action noisy_action(const nn::ConstMatrixMap& u, Eigen::Index row, bool explore, ExplorationState* stream);
  // Noise for dimension j: Gaussian, or the stream's OU step when stream is given.
  float noise(int j, ExplorationState* stream);

  ActionBox box_;
  NoiseKind noise_kind_;
  float noise_sigma_, ou_theta_, ou_dt_;
  int learning_starts_;
};

}  // namespace tcrl::agents
