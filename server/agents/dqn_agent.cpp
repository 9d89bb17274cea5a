#include "agents/dqn_agent.h"

#include <stdexcept>
#include <string>

#include "agents/config_fields.h"
#include "agents/learning_state.h"
#include "agents/random_streams.h"
#include "agents/target_update.h"

namespace tcrl::agents {
namespace {

nn::MlpSpec q_network(const DqnConfig& config, int obs_dim, int n_actions) {
  return {obs_dim, config.hidden, n_actions, nn::Activation::relu, nn::Activation::identity};
}

template <class Config>
const Config& validated(const Config& config, int obs_dim, const ActionSpace& action) {
  validate(config);
  if (obs_dim <= 0) throw ConfigError("obs_dim", "obs_dim = " + std::to_string(obs_dim) + " must be >= 1");
  if (action.n < 2) {
    throw ConfigError("action", "DQN needs a discrete action space with n >= 2, got n = " + std::to_string(action.n));
  }
  if (action.has_continuous()) throw ConfigError("action", "DQN needs a discrete action space and no box part");
  return config;
}

}  // namespace

double DqnAgent::memory_bytes(const DqnConfig& config, int obs_dim, const ActionSpace& action) {
  const int n_actions = action.n;
  const nn::MlpSpec q = q_network(config, obs_dim, n_actions);
  return nn::Mlp::memory_bytes(q, 2 * config.batch) + nn::Mlp::memory_bytes(q, config.batch) +
         nn::Mlp::memory_bytes(q, Policy::kMaxBatch) +  // the session's published policy
         ReplayBuffer::memory_bytes(config.replay_capacity, obs_dim, true, 0) +
         sizeof(float) * 2.0 * config.batch * (obs_dim + n_actions);  // the mini-batch and the loss buffers
}

double DqnAgent::step_flops(const DqnConfig& config, int obs_dim, const ActionSpace& action) {
  // The target on s', then the online net forward and backward on s (and s' for double DQN
  // or the TC loss: counted for both, as the TC variant's config is this one's).
  const double b = config.batch, macs = nn::Mlp::row_multiply_adds(q_network(config, obs_dim, action.n));
  return 2 * macs * (b + 3 * 2 * b);
}

DqnAgent::DqnAgent(std::string algo, const DqnConfig& config, int obs_dim, const ActionSpace& action,
                   std::uint64_t seed)
    : DqnAgent(std::move(algo), validated(config, obs_dim, action), std::nullopt, obs_dim, action, seed) {}

DqnAgent::DqnAgent(std::string algo, const TcDqnConfig& config, int obs_dim, const ActionSpace& action,
                   std::uint64_t seed)
    : DqnAgent(std::move(algo), validated(config, obs_dim, action), config.tc, obs_dim, action, seed) {}

DqnAgent::DqnAgent(std::string algo, const DqnConfig& config, std::optional<TcSettings> tc, int obs_dim,
                   const ActionSpace& action, std::uint64_t seed)
    : OffPolicyAgent(std::move(algo), config, obs_dim, action),
      tc_(tc),
      init_rng_(stream_rng(seed, RandomStream::init)),
      replay_rng_(stream_rng(seed, RandomStream::replay)),
      online_(q_network(config, obs_dim, action.n), 2 * config.batch, init_rng_),
      target_(q_network(config, obs_dim, action.n), config.batch, init_rng_),
      adam_({config.lr}),
      exploration_(config, action.n),
      loss_(config.batch, action.n),
      loss_settings_{config.gamma, config.loss, config.huber_delta, config.double_dqn,
                     tc ? std::optional<float>(tc->weight) : std::nullopt},
      target_updater_({config.target_update, config.target_every, config.tau, tc ? tc->eta : std::nullopt}) {
  target_.copy_weights_from(online_);
}

int DqnAgent::greedy_action(std::span<const float> obs) {
  if (static_cast<int>(obs.size()) != obs_dim_) {
    throw std::invalid_argument("obs has " + std::to_string(obs.size()) + " values, expected " + std::to_string(obs_dim_));
  }
  const nn::ConstMatrixMap q = online_.forward(Eigen::Map<const nn::Matrix>(obs.data(), 1, obs_dim_));
  return EpsilonGreedy::greedy(q, 0);
}

void DqnAgent::greedy_actions(const nn::ConstMatrixRef& obs, std::vector<int>& out) {
  if (obs.cols() != obs_dim_) {
    throw std::invalid_argument("obs has " + std::to_string(obs.cols()) + " columns, expected " + std::to_string(obs_dim_));
  }
  out.resize(static_cast<std::size_t>(obs.rows()));
  const Eigen::Index chunk = online_.max_batch();
  for (Eigen::Index from = 0; from < obs.rows(); from += chunk) {
    const Eigen::Index n = std::min(chunk, obs.rows() - from);
    const nn::ConstMatrixMap q = online_.forward(obs.middleRows(from, n));
    for (Eigen::Index i = 0; i < n; ++i) out[static_cast<std::size_t>(from + i)] = EpsilonGreedy::greedy(q, static_cast<int>(i));
  }
}

std::unique_ptr<Policy> DqnAgent::make_policy(std::uint64_t seed) const {
  auto policy = std::make_unique<DqnPolicy>(q_network(config_, obs_dim_, action_space_.n), exploration_, seed);
  publish(*policy);
  return policy;
}

void DqnAgent::publish(Policy& policy) const {
  auto& dqn = dynamic_cast<DqnPolicy&>(policy);
  dqn.net().copy_weights_from(online_);
  dqn.set_exploration(exploration_);
}

void DqnAgent::adopt_acting_nets(const Policy& policy) {
  online_.copy_weights_from(*policy.acting_nets().at(0));
  target_.copy_weights_from(online_);
}

void DqnAgent::check_action(const Action& action) const {
  if (action.discrete < 0 || action.discrete >= action_space_.n) {
    throw std::invalid_argument("action " + std::to_string(action.discrete) + " is out of range: expected 0 to " +
                                std::to_string(action_space_.n - 1));
  }
}

void DqnAgent::restart_exploration(std::int64_t from_env_steps) {
  exploration_ = EpsilonGreedy(config_, action_space_.n, from_env_steps);
}

void DqnAgent::train_step() {
  replay_.sample(config_.batch, replay_rng_, batch_);
  loss_settings_.bc_weight = config_.bc_weight;  // live settings: configure may change them
  loss_settings_.bc_margin = config_.bc_margin;
  const LossTerms terms = loss_.compute(online_, target_, batch_, loss_settings_);
  ++stats_.gradient_steps;
  // An overflow must not reach the weights: Adam also refuses gradients it cannot square.
  bool applied = terms.finite();
  if (applied) {
    if (config_.grad_clip > 0.0f) online_.clip_grad_norm(config_.grad_clip);
    applied = adam_.step(online_);
  }
  if (applied) {
    stats_.last_td_loss = terms.td;
    stats_.last_tc_loss = terms.tc;
  } else {
    ++stats_.nonfinite_steps;
  }
  target_updater_.after_step(applied, terms.tc, online_, target_, stats_);
}

bool DqnAgent::nets_finite() const { return online_.weights_finite() && target_.weights_finite(); }

void DqnAgent::save_head(nn::StateWriter& out) const {
  out.mlp(online_);
  out.mlp(target_);
  out.i64(adam_.steps());
  out.rng(replay_rng_);
  target_updater_.save(out);
}

void DqnAgent::load_head(nn::StateReader& in) {
  in.mlp(online_, "Q-network");
  in.mlp(target_, "target Q-network");
  adam_.restore_steps(in.i64());
  in.rng(replay_rng_);
  target_updater_.load(in);
}

}  // namespace tcrl::agents
