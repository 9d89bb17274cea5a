#include "agents/ddpg_agent.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "agents/config_fields.h"
#include "agents/update_schedule.h"

namespace tcrl::agents {
namespace {

template <class Config>
const Config& validated(const Config& config, int obs_dim, const ActionSpace& action) {
  validate(config);
  validate(action);
  if (obs_dim <= 0) throw ConfigError("obs_dim", "obs_dim = " + std::to_string(obs_dim) + " must be >= 1");
  if (action.has_discrete() || action.continuous_dim() == 0) {
    throw ConfigError("action", "DDPG needs a box action space (low/high) and no discrete part");
  }
  return config;
}

nn::MlpSpec actor_spec(const DdpgConfig& c, int obs_dim, int action_dim) {
  return {obs_dim, c.actor_hidden, action_dim, nn::Activation::relu, nn::Activation::tanh};
}

nn::MlpSpec critic_spec(const DdpgConfig& c, int obs_dim, int action_dim) {
  return {obs_dim + action_dim, c.critic_hidden, 1, nn::Activation::relu, nn::Activation::identity};
}

}  // namespace

DdpgAgent::DdpgAgent(const DdpgConfig& config, int obs_dim, const ActionSpace& action,
                     std::uint64_t seed)
    : DdpgAgent(validated(config, obs_dim, action), std::nullopt, obs_dim, action, seed) {}

DdpgAgent::DdpgAgent(const TcDdpgConfig& config, int obs_dim, const ActionSpace& action,
                     std::uint64_t seed)
    : DdpgAgent(validated(config, obs_dim, action), config.tc, obs_dim, action, seed) {}

DdpgAgent::DdpgAgent(const DdpgConfig& config, std::optional<TcSettings> tc, int obs_dim,
                     const ActionSpace& action, std::uint64_t seed)
    : algo_(tc ? "tc-ddpg" : "ddpg"),
      config_(config),
      tc_(tc),
      obs_dim_(obs_dim),
      action_dim_(action.continuous_dim()),
      action_space_(action),
      rng_(seed),
      actor_(actor_spec(config, obs_dim, action_dim_), config.batch, rng_),
      critic_(critic_spec(config, obs_dim, action_dim_), 2 * config.batch, rng_),
      target_actor_(actor_spec(config, obs_dim, action_dim_), config.batch, rng_),
      target_critic_(critic_spec(config, obs_dim, action_dim_), config.batch, rng_),
      actor_adam_({config.actor_lr}),
      critic_adam_({config.critic_lr}),
      replay_(config.replay_capacity, obs_dim, false, action_dim_),
      critic_input_(2 * config.batch, obs_dim + action_dim_),
      target_action_(config.batch, action_dim_),
      d_critic_(2 * config.batch, 1),
      d_actor_(config.batch, action_dim_),
      error_(config.batch),
      loss_grad_(config.batch) {
  const Eigen::Map<const Eigen::RowVectorXf> low(action.low.data(), action_dim_);
  const Eigen::Map<const Eigen::RowVectorXf> high(action.high.data(), action_dim_);
  center_ = 0.5f * (high + low);
  half_range_ = 0.5f * (high - low);
  target_actor_.copy_weights_from(actor_);
  target_critic_.copy_weights_from(critic_);
}

void DdpgAgent::check_obs(std::span<const float> obs) const {
  if (static_cast<int>(obs.size()) != obs_dim_) {
    throw std::invalid_argument("obs has " + std::to_string(obs.size()) + " values, expected " +
                                std::to_string(obs_dim_));
  }
}

void DdpgAgent::to_action_units(nn::MatrixRef u) const {
  u.array().rowwise() *= half_range_.array();
  u.rowwise() += center_;
}

void DdpgAgent::begin_episode(ExplorationState& stream) const {
  stream.ou_noise.assign(action_dim_, 0.0f);
}

Action DdpgAgent::act(std::span<const float> obs, bool explore, ExplorationState& stream) {
  check_obs(obs);
  Action action;
  action.continuous.resize(action_dim_);
  if (explore && stats_.env_steps < config_.learning_starts) {
    for (int j = 0; j < action_dim_; ++j) {
      action.continuous[j] = std::uniform_real_distribution<float>(
          action_space_.low[j], action_space_.high[j])(rng_);
    }
    return action;
  }
  const nn::ConstMatrixMap u = actor_.forward(Eigen::Map<const nn::Matrix>(obs.data(), 1, obs_dim_));
  std::normal_distribution<float> normal(0.0f, 1.0f);
  if (explore && config_.noise == NoiseKind::ornstein_uhlenbeck &&
      static_cast<int>(stream.ou_noise.size()) != action_dim_) {
    begin_episode(stream);
  }
  for (int j = 0; j < action_dim_; ++j) {
    float a = center_[j] + half_range_[j] * u(0, j);
    if (explore) {
      const float sigma = config_.noise_sigma * half_range_[j];
      if (config_.noise == NoiseKind::gaussian) {
        a += sigma * normal(rng_);
      } else {
        float& x = stream.ou_noise[j];
        x += config_.ou_theta * (0.0f - x) * config_.ou_dt +
             sigma * std::sqrt(config_.ou_dt) * normal(rng_);
        a += x;
      }
    }
    action.continuous[j] = std::clamp(a, action_space_.low[j], action_space_.high[j]);
  }
  return action;
}

void DdpgAgent::observe(const Transition& t) {
  if (static_cast<int>(t.action.continuous.size()) != action_dim_) {
    throw std::invalid_argument("action has " + std::to_string(t.action.continuous.size()) +
                                " values, expected " + std::to_string(action_dim_));
  }
  replay_.add(t.obs, -1, t.action.continuous, t.reward, t.next_obs, t.terminated, t.truncated);
  ++stats_.env_steps;
}

std::int64_t DdpgAgent::gradient_steps_due() const {
  return gradient_steps_owed(stats_.env_steps, config_.learning_starts, config_.batch,
                             config_.updates_per_step, stats_.gradient_steps);
}

float DdpgAgent::q_value(std::span<const float> obs, std::span<const float> action) {
  check_obs(obs);
  if (static_cast<int>(action.size()) != action_dim_) {
    throw std::invalid_argument("action has " + std::to_string(action.size()) + " values, expected " +
                                std::to_string(action_dim_));
  }
  nn::Matrix input(1, obs_dim_ + action_dim_);
  input.leftCols(obs_dim_) = Eigen::Map<const nn::Matrix>(obs.data(), 1, obs_dim_);
  input.rightCols(action_dim_) = Eigen::Map<const nn::Matrix>(action.data(), 1, action_dim_);
  return critic_.forward(input)(0, 0);
}

void DdpgAgent::train_step() {
  replay_.sample(config_.batch, rng_, batch_);
  const float tc_loss = train_critic();
  train_actor();
  ++stats_.gradient_steps;
  update_targets(tc_loss);
}

float DdpgAgent::train_critic() {
  const int n = config_.batch;
  // a~' = clip(mu^-(s') + clip(N'), low, high), N' per sample (zero for plain DDPG)
  target_action_ = target_actor_.forward(batch_.next_obs());
  to_action_units(target_action_);
  if (config_.target_noise > 0.0f) {
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < action_dim_; ++j) {
        const float bound = config_.target_noise_clip * half_range_[j];
        const float noise = config_.target_noise * half_range_[j] * normal(rng_);
        target_action_(i, j) += std::clamp(noise, -bound, bound);
      }
    }
  }
  for (int j = 0; j < action_dim_; ++j) {
    target_action_.col(j) =
        target_action_.col(j).cwiseMax(action_space_.low[j]).cwiseMin(action_space_.high[j]);
  }

  critic_input_.topRows(n).leftCols(obs_dim_) = batch_.obs();
  critic_input_.topRows(n).rightCols(action_dim_) = batch_.continuous;
  critic_input_.middleRows(n, n).leftCols(obs_dim_) = batch_.next_obs();
  critic_input_.middleRows(n, n).rightCols(action_dim_) = target_action_;

  const nn::ConstMatrixMap q_next_target = target_critic_.forward(
      nn::ConstMatrixMap(critic_input_.data() + critic_input_.cols() * n, n, critic_input_.cols()));
  const int rows = tc_ ? 2 * n : n;
  const nn::ConstMatrixMap q = critic_.forward(nn::top_rows(critic_input_, rows));

  for (int i = 0; i < n; ++i) {
    const float y = batch_.reward[i] + config_.gamma * batch_.not_terminal[i] * q_next_target(i, 0);
    error_[i] = q(i, 0) - y;
  }
  const float td_loss = nn::regression_loss(nn::LossKind::mse, 1.0f, error_, loss_grad_);
  d_critic_.col(0).head(n) = loss_grad_;

  float tc_loss = 0.0f;
  if (tc_) {
    // L_TC = 1/2 mean_i (Q(s'_i, a~'_i) - Q^-(s'_i, a~'_i))^2
    double sum_sq = 0.0;
    for (int i = 0; i < n; ++i) {
      const float diff = q(n + i, 0) - q_next_target(i, 0);
      sum_sq += double(diff) * diff;
      d_critic_(n + i, 0) = tc_->weight * diff / n;
    }
    tc_loss = static_cast<float>(0.5 * sum_sq / n);
  }
  critic_.backward(nn::top_rows(d_critic_, rows));
  if (config_.grad_clip > 0.0f) critic_.clip_grad_norm(config_.grad_clip);
  critic_adam_.step(critic_);
  stats_.last_td_loss = td_loss;
  stats_.last_tc_loss = tc_loss;
  return tc_loss;
}

void DdpgAgent::train_actor() {
  const int n = config_.batch;
  // ascend mean_i Q(s_i, mu(s_i)): dL/dQ = -1/n, chained through the critic's input
  nn::Matrix& policy_action = target_action_;  // reuse the n x action_dim buffer
  policy_action = actor_.forward(batch_.obs());
  to_action_units(policy_action);
  critic_input_.topRows(n).rightCols(action_dim_) = policy_action;
  critic_.forward(nn::top_rows(critic_input_, n));
  d_critic_.topRows(n).setConstant(-1.0f / n);
  const nn::ConstMatrixMap d_input = critic_.backward(nn::top_rows(d_critic_, n), false);
  d_actor_ = d_input.rightCols(action_dim_);
  d_actor_.array().rowwise() *= half_range_.array();
  actor_.backward(d_actor_);
  if (config_.grad_clip > 0.0f) actor_.clip_grad_norm(config_.grad_clip);
  actor_adam_.step(actor_);
}

void DdpgAgent::update_targets(float tc_loss) {
  target_actor_.polyak_from(actor_, config_.tau);
  const bool polyak = config_.critic_target == TargetUpdate::polyak;
  if (!polyak && stats_.gradient_steps % config_.target_every != 0) return;
  if (tc_ && tc_->eta && tc_loss > *tc_->eta) {
    ++stats_.skipped_target_updates;
    return;
  }
  if (polyak) {
    target_critic_.polyak_from(critic_, config_.tau);
  } else {
    target_critic_.copy_weights_from(critic_);
  }
  ++stats_.target_updates;
}

AgentStats DdpgAgent::stats() const {
  AgentStats s = stats_;
  s.noise_scale = config_.noise_sigma * half_range_[0];
  return s;
}

}  // namespace tcrl::agents
