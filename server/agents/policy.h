// A policy: what acting needs, apart from learning, made of three parts:
//   - observation preprocessing: the session's input scaling (agents/input_scaler.h), so
//     raw plant signals are scaled exactly as they are for learning;
//   - the acting net (the Q-net or the actor), its own copy, which the agent publishes into
//     (Agent::publish) after it trains;
//   - exploration (agents/exploration.h) with its own generator.
// A server acts from a policy while a learner thread trains the agent's nets; tcrl-train
// acts the same way. A hybrid policy is two heads under one preprocessing.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "agents/action.h"
#include "agents/action_box.h"
#include "agents/config.h"
#include "agents/exploration.h"
#include "agents/input_scaler.h"
#include "nn/mlp.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// How an exported policy computes its action from its nets (service/policy_export.h):
// argmax of a Q-net; a tanh actor scaled to the box; a hybrid's argmax, then its actor given
// the choice; or none, for a policy whose acting is no such rule (export refuses it).
enum class ExportKind { none, argmax, box, hybrid };

class Policy {
 public:
  // Rows a batch forward pass takes at once; larger batches are split.
  static constexpr int kMaxBatch = 256;

  virtual ~Policy() = default;

  // The preprocessing: raw observations go through scaler before the nets. The scaler is
  // not owned; it must outlive the policy and change only on the thread that acts. Without
  // one, observations reach the nets as sent (cast to float).
  void set_input_scaler(const InputScaler* scaler) { scaler_ = scaler; }
  const InputScaler* input_scaler() const { return scaler_; }

  // One raw observation of obs_dim() values. With explore, the exploration applies;
  // env_steps (transitions seen so far) drives epsilon decay and the random warm-up.
  // Throws std::invalid_argument on a wrong observation size.
  Action act(std::span<const double> obs, bool explore, ExplorationState& stream, std::int64_t env_steps);
  // One action per row: rows holds n_rows raw observations one after another. streams, when
  // not empty, holds one exploration state per row (row i explores with streams[i]: an OU
  // process of its own); empty streams mean independent rows, for which OU noise is
  // Gaussian. Throws std::invalid_argument on a wrong row width or number of streams.
  std::vector<Action> act_batch(std::span<const double> rows, std::size_t n_rows, bool explore,
                                std::int64_t env_steps, std::span<ExplorationState> streams = {});
  // The same on observations already preprocessed, as the nets see them (rows of obs_dim()).
  std::vector<Action> act_preprocessed(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                                       std::span<ExplorationState> streams = {});

  // Resets the stream's exploration process at an episode start.
  virtual void begin_episode(ExplorationState& stream) const = 0;

  // A copy that acts as this one does now (nets, exploration, generators) and keeps its
  // input scaler pointer: agents/frozen_policy.h points it at a frozen copy of the scaling.
  virtual std::unique_ptr<Policy> clone() const = 0;
  // The acting nets' weights (the kept best policy in a checkpoint); load_nets throws
  // std::runtime_error when the state holds other shapes.
  virtual void save_nets(nn::StateWriter& out) const { out.mlp(net_); }
  virtual void load_nets(nn::StateReader& in) { in.mlp(net_, "kept policy net"); }

  // The generators' state, for checkpoints (the nets are republished from the agent).
  virtual void save_rng(nn::StateWriter& out) const { out.rng(rng_); }
  virtual void load_rng(nn::StateReader& in) { in.rng(rng_); }

  // The acting net; agents copy their weights into it to publish a new snapshot.
  nn::Mlp& net() { return net_; }
  // Every net acting uses, in the order they run (a hybrid's Q-net, then its actor).
  virtual std::vector<const nn::Mlp*> acting_nets() const { return {&net_}; }
  // What an export of this policy says it is; none refuses export.
  virtual ExportKind export_kind() const = 0;
  int obs_dim() const { return net_.n_in(); }

 protected:
  Policy(const nn::MlpSpec& spec, std::uint64_t seed);
  // Actions for the preprocessed rows of obs (at most kMaxBatch), appended to out; streams
  // is empty or has one state per row.
  virtual void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                        std::span<ExplorationState> streams, std::vector<Action>& out) = 0;

  nn::Rng rng_;
  nn::Mlp net_;

 private:
  const InputScaler* scaler_ = nullptr;
};

// Epsilon-greedy on a Q-network.
class DqnPolicy final : public Policy {
 public:
  DqnPolicy(const nn::MlpSpec& q_net, const EpsilonGreedy& exploration, std::uint64_t seed);
  void begin_episode(ExplorationState&) const override {}
  std::unique_ptr<Policy> clone() const override { return std::make_unique<DqnPolicy>(*this); }
  ExportKind export_kind() const override { return ExportKind::argmax; }
  // The agent publishes its exploration settings with its weights (they change on configure).
  void set_exploration(const EpsilonGreedy& exploration) { exploration_ = exploration; }

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                std::span<ExplorationState> streams, std::vector<Action>& out) override;
  EpsilonGreedy exploration_;
};

// A tanh actor scaled to the box, plus the box noise (uniform actions during the warm-up).
class DdpgPolicy final : public Policy {
 public:
  DdpgPolicy(const nn::MlpSpec& actor, const BoxNoise& exploration, const ActionSpace& space, std::uint64_t seed);
  void begin_episode(ExplorationState& stream) const override { exploration_.begin_episode(stream); }
  std::unique_ptr<Policy> clone() const override { return std::make_unique<DdpgPolicy>(*this); }
  ExportKind export_kind() const override { return ExportKind::box; }
  void set_exploration(const BoxNoise& exploration) { exploration_ = exploration; }

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                std::span<ExplorationState> streams, std::vector<Action>& out) override;

  ActionBox box_;
  BoxNoise exploration_;
};

}  // namespace tcrl::agents
