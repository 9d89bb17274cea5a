#include "agents/policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::agents {

namespace {

// A DDPG stream's state, which only a DDPG policy (or a hybrid's DDPG head) makes.
OuNoise& noise_of(ActorState& state) {
  auto* noise = dynamic_cast<OuNoise*>(&state);
  if (noise == nullptr) throw std::logic_error("an actor stream's state was made by another kind of policy");
  return *noise;
}

// A policy's net is overwritten by the first publish, so its initial weights come from a
// generator of their own rather than from the exploration stream.
nn::Mlp unpublished_net(const nn::MlpSpec& spec) {
  nn::Rng unused(0);
  return nn::Mlp(spec, Policy::kMaxBatch, unused);
}

// A stream that keeps nothing between acts.
struct Stateless final : ActorState {};

}  // namespace

double Policy::copy_bytes() const {
  double bytes = 0.0;
  for (const nn::Mlp* net : acting_nets()) bytes += net->memory_bytes();
  return bytes;
}

ActorSlot Policy::make_actor_state() const { return std::make_unique<Stateless>(); }

void Policy::begin_episode(ActorSlot& slot) const {
  if (!slot) slot = make_actor_state();
  reset_actor_state(*slot);
}

Action Policy::act(const ActContext& context, ActorSlot& slot) {
  if (static_cast<int>(context.obs.size()) != obs_dim()) {
    throw std::invalid_argument("obs has " + std::to_string(context.obs.size()) + " values, expected " +
                                std::to_string(obs_dim()));
  }
  return act_one(context, slot);
}

Action Policy::act_one(const ActContext& context, ActorSlot& slot) {
  return act_batch(context.obs, 1, context.explore, context.env_steps, std::span(&slot, 1)).front();
}

std::vector<float> Policy::preprocess(std::span<const double> raw) const {
  std::vector<float> out(raw.size());
  if (scaler_ != nullptr) {
    scaler_->scale_into(raw, out);
  } else {
    std::transform(raw.begin(), raw.end(), out.begin(), [](double x) { return static_cast<float>(x); });
  }
  return out;
}

std::vector<Action> Policy::act_batch(std::span<const double> rows, std::size_t n_rows, bool explore,
                                      std::int64_t env_steps, std::span<ActorSlot> slots) {
  if (n_rows == 0 || rows.size() != n_rows * static_cast<std::size_t>(obs_dim())) {
    throw std::invalid_argument(std::to_string(rows.size()) + " observation values for " + std::to_string(n_rows) +
                                " rows of " + std::to_string(obs_dim()));
  }
  std::vector<float> preprocessed(rows.size());
  const std::size_t width = static_cast<std::size_t>(obs_dim());
  for (std::size_t r = 0; r < n_rows; ++r) {
    const auto raw = rows.subspan(r * width, width);
    const auto out = std::span(preprocessed).subspan(r * width, width);
    if (scaler_ != nullptr) {
      scaler_->scale_into(raw, out);
    } else {
      std::transform(raw.begin(), raw.end(), out.begin(), [](double x) { return static_cast<float>(x); });
    }
  }
  const Eigen::Map<const nn::Matrix> obs(preprocessed.data(), static_cast<Eigen::Index>(n_rows), obs_dim());
  return act_preprocessed(obs, explore, env_steps, slots);
}

std::vector<Action> Policy::act_preprocessed(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                                             std::span<ActorSlot> slots) {
  if (obs.cols() != obs_dim()) {
    throw std::invalid_argument("obs rows have " + std::to_string(obs.cols()) + " values, expected " +
                                std::to_string(obs_dim()));
  }
  if (!slots.empty() && static_cast<Eigen::Index>(slots.size()) != obs.rows()) {
    throw std::invalid_argument(std::to_string(slots.size()) + " exploration streams for " +
                                std::to_string(obs.rows()) + " rows");
  }
  for (ActorSlot& slot : slots) {
    if (!slot) slot = make_actor_state();
  }
  std::vector<Action> actions;
  actions.reserve(obs.rows());
  for (Eigen::Index start = 0; start < obs.rows(); start += kMaxBatch) {
    const Eigen::Index n = std::min<Eigen::Index>(kMaxBatch, obs.rows() - start);
    act_rows(obs.middleRows(start, n), explore, env_steps, slots.empty() ? slots : slots.subspan(start, n), actions);
  }
  return actions;
}

NetPolicy::NetPolicy(const nn::MlpSpec& spec, std::uint64_t seed) : rng_(seed), net_(unpublished_net(spec)) {}

DqnPolicy::DqnPolicy(const nn::MlpSpec& q_net, const EpsilonGreedy& exploration, std::uint64_t seed)
    : NetPolicy(q_net, seed), exploration_(exploration) {}

void DqnPolicy::act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps, std::span<ActorSlot>,
                         std::vector<Action>& out) {
  const float eps = exploration_.epsilon(env_steps);
  const nn::ConstMatrixMap q = net_.forward(obs);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) out.push_back({exploration_.choose(q, i, explore, eps, rng_), {}});
}

DdpgPolicy::DdpgPolicy(const nn::MlpSpec& actor, const BoxNoise& exploration, const ActionSpace& space,
                       std::uint64_t seed)
    : NetPolicy(actor, seed), box_(space), exploration_(exploration) {}

ActorSlot DdpgPolicy::make_actor_state() const {
  auto noise = std::make_unique<OuNoise>();
  exploration_.reset(*noise);
  return noise;
}

void DdpgPolicy::reset_actor_state(ActorState& state) const { exploration_.reset(noise_of(state)); }

void DdpgPolicy::act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                          std::span<ActorSlot> slots, std::vector<Action>& out) {
  if (explore && exploration_.warming_up(env_steps)) {
    for (Eigen::Index i = 0; i < obs.rows(); ++i) out.push_back(exploration_.uniform_action(rng_));
    return;
  }
  const nn::ConstMatrixMap u = net_.forward(obs);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    Action action;
    for (Eigen::Index j = 0; j < box_.low.size(); ++j) {
      // Never a non-finite action: an actor that is no longer finite (stats: nets_finite)
      // acts at the box's centre.
      const float a = box_.center[j] + box_.half_range[j] * u(i, j);
      action.continuous.push_back(std::isfinite(a) ? a : box_.center[j]);
    }
    if (explore) exploration_.perturb(action.continuous, env_steps, rng_, slots.empty() ? nullptr : &noise_of(*slots[i]));
    for (Eigen::Index j = 0; j < box_.low.size(); ++j) {
      action.continuous[j] = std::clamp(action.continuous[j], box_.low[j], box_.high[j]);
    }
    out.push_back(std::move(action));
  }
}

}  // namespace tcrl::agents
