// A policy: what acting needs, apart from learning. Every policy acts from an ActContext
// (agents/acting.h) through the session's input scaling (agents/input_scaler.h), so raw
// plant signals are scaled exactly as they are for learning, and makes the per-stream
// state it keeps between acts. Agents publish into it (Agent::publish) after they train.
// A server acts from a policy while a learner thread trains the agent; tcrl-train acts the
// same way.
//
// NetPolicy is today's kind: an acting net (the Q-net or the actor, its own copy) plus
// exploration (agents/exploration.h) with its own generator. A hybrid policy is two of
// them under one preprocessing.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "agents/acting.h"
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

  // The preprocessing: raw observations go through scaler before the policy sees them. The
  // scaler is not owned; it must outlive the policy and change only on the thread that
  // acts. Without one, observations are taken as sent (cast to float).
  void set_input_scaler(const InputScaler* scaler) { scaler_ = scaler; }
  const InputScaler* input_scaler() const { return scaler_; }

  // A stream's episode starts: its state is made when the slot is empty, then reset.
  void begin_episode(ActorSlot& slot) const;
  // One action for context.obs (raw, obs_dim() values) with the stream's state in slot
  // (made when empty). With context.explore the exploration applies; context.env_steps
  // drives its schedules. Throws std::invalid_argument on a wrong observation size.
  Action act(const ActContext& context, ActorSlot& slot);
  // One action per row: rows holds n_rows raw observations one after another. slots, when
  // not empty, holds one stream state per row (row i acts with slots[i]: for an actor, an
  // OU process of its own); empty slots mean independent rows, for which OU noise is
  // Gaussian. Throws std::invalid_argument on a wrong row width or number of slots.
  std::vector<Action> act_batch(std::span<const double> rows, std::size_t n_rows, bool explore,
                                std::int64_t env_steps, std::span<ActorSlot> slots = {});
  // The same on observations already preprocessed (rows of obs_dim()).
  std::vector<Action> act_preprocessed(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                                       std::span<ActorSlot> slots = {});

  // A copy that acts as this one does now (nets, exploration, generators) and keeps its
  // input scaler pointer: agents/frozen_policy.h points it at a frozen copy of the scaling.
  virtual std::unique_ptr<Policy> clone() const = 0;
  // The acting nets' weights (the kept best policy in a checkpoint); load_nets throws
  // std::runtime_error when the state holds other shapes.
  virtual void save_nets(nn::StateWriter& out) const = 0;
  virtual void load_nets(nn::StateReader& in) = 0;
  // The generators' state, for checkpoints (the nets are republished from the agent).
  virtual void save_rng(nn::StateWriter& out) const = 0;
  virtual void load_rng(nn::StateReader& in) = 0;
  // Every net acting uses, in the order they run (a hybrid's Q-net, then its actor).
  virtual std::vector<const nn::Mlp*> acting_nets() const = 0;
  // What an export of this policy says it is; none refuses export.
  virtual ExportKind export_kind() const = 0;
  virtual int obs_dim() const = 0;
  // The forecast an act may carry (ActContext::ahead): up to rows rows of the values of
  // these observation components; none: the policy reads no forecast. rows is how far the
  // policy plans (0: it does not plan, and ActContext::steps_left means nothing to it).
  struct ForecastShape {
    std::vector<int> exogenous;
    std::size_t rows = 0;
    std::size_t width() const { return exogenous.size(); }
  };
  virtual ForecastShape forecast_shape() const { return {}; }
  // What a copy of it holds, in bytes (a kept best, an evaluation round's): its acting nets.
  virtual double copy_bytes() const;
  // A new stream's state. The default is a stream that keeps nothing between acts.
  virtual ActorSlot make_actor_state() const;
  // Puts a stream's state back to an episode's start (it was made by make_actor_state).
  virtual void reset_actor_state(ActorState&) const {}

 protected:
  // One act, after act() checked the observation's size. The default acts as a batch of
  // one row; a policy that reads the context's forecast overrides it.
  virtual Action act_one(const ActContext& context, ActorSlot& slot);
  // One raw observation through the input scaling.
  std::vector<float> preprocess(std::span<const double> raw) const;
  // Actions for the preprocessed rows of obs (at most kMaxBatch), appended to out; slots is
  // empty or has one filled slot per row.
  virtual void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                        std::span<ActorSlot> slots, std::vector<Action>& out) = 0;

 private:
  const InputScaler* scaler_ = nullptr;
};

// A policy that acts with one net and a generator of its own.
class NetPolicy : public Policy {
 public:
  void save_nets(nn::StateWriter& out) const override { out.mlp(net_); }
  void load_nets(nn::StateReader& in) override { in.mlp(net_, "kept policy net"); }
  void save_rng(nn::StateWriter& out) const override { out.rng(rng_); }
  void load_rng(nn::StateReader& in) override { in.rng(rng_); }
  std::vector<const nn::Mlp*> acting_nets() const override { return {&net_}; }
  int obs_dim() const override { return net_.n_in(); }
  // The acting net; agents copy their weights into it to publish a new snapshot.
  nn::Mlp& net() { return net_; }

 protected:
  NetPolicy(const nn::MlpSpec& spec, std::uint64_t seed);

  nn::Rng rng_;
  nn::Mlp net_;
};

// Epsilon-greedy on a Q-network.
class DqnPolicy final : public NetPolicy {
 public:
  DqnPolicy(const nn::MlpSpec& q_net, const EpsilonGreedy& exploration, std::uint64_t seed);
  std::unique_ptr<Policy> clone() const override { return std::make_unique<DqnPolicy>(*this); }
  ExportKind export_kind() const override { return ExportKind::argmax; }
  // The agent publishes its exploration settings with its weights (they change on configure).
  void set_exploration(const EpsilonGreedy& exploration) { exploration_ = exploration; }

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                std::span<ActorSlot> slots, std::vector<Action>& out) override;
  EpsilonGreedy exploration_;
};

// A tanh actor scaled to the box, plus the box noise (uniform actions during the warm-up).
// A stream's state is its OU noise process.
class DdpgPolicy final : public NetPolicy {
 public:
  DdpgPolicy(const nn::MlpSpec& actor, const BoxNoise& exploration, const ActionSpace& space, std::uint64_t seed);
  std::unique_ptr<Policy> clone() const override { return std::make_unique<DdpgPolicy>(*this); }
  ExportKind export_kind() const override { return ExportKind::box; }
  void set_exploration(const BoxNoise& exploration) { exploration_ = exploration; }

  ActorSlot make_actor_state() const override;
  void reset_actor_state(ActorState& state) const override;

 private:
  void act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                std::span<ActorSlot> slots, std::vector<Action>& out) override;

  ActionBox box_;
  BoxNoise exploration_;
};

}  // namespace tcrl::agents
