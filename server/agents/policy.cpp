#include "agents/policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::agents {

namespace {

// A policy's net is overwritten by the first publish, so its initial weights come from a
// generator of their own rather than from the exploration stream.
nn::Mlp unpublished_net(const nn::MlpSpec& spec) {
  nn::Rng unused(0);
  return nn::Mlp(spec, Policy::kMaxBatch, unused);
}

}  // namespace

Policy::Policy(const nn::MlpSpec& spec, std::uint64_t seed) : rng_(seed), net_(unpublished_net(spec)) {}

void Policy::check_obs(std::span<const float> obs) const {
  if (static_cast<int>(obs.size()) != obs_dim()) {
    throw std::invalid_argument("obs has " + std::to_string(obs.size()) + " values, expected " +
                                std::to_string(obs_dim()));
  }
}

std::vector<Action> Policy::act_batch(const nn::ConstMatrixRef& obs, bool explore,
                                      std::int64_t env_steps, std::span<ExplorationState> streams) {
  if (obs.cols() != obs_dim()) {
    throw std::invalid_argument("obs rows have " + std::to_string(obs.cols()) +
                                " values, expected " + std::to_string(obs_dim()));
  }
  if (!streams.empty() && static_cast<Eigen::Index>(streams.size()) != obs.rows()) {
    throw std::invalid_argument(std::to_string(streams.size()) + " exploration streams for " +
                                std::to_string(obs.rows()) + " rows");
  }
  std::vector<Action> actions;
  actions.reserve(obs.rows());
  for (Eigen::Index start = 0; start < obs.rows(); start += kMaxBatch) {
    const Eigen::Index n = std::min<Eigen::Index>(kMaxBatch, obs.rows() - start);
    act_rows(obs.middleRows(start, n), explore, env_steps,
             streams.empty() ? streams : streams.subspan(start, n), actions);
  }
  return actions;
}

DqnPolicy::DqnPolicy(const nn::MlpSpec& q_net, const DqnConfig& config, std::uint64_t seed)
    : Policy(q_net, seed),
      eps_schedule_(config.eps_schedule),
      eps_start_(config.eps_start),
      eps_end_(config.eps_end),
      eps_decay_(config.eps_decay),
      eps_decay_steps_(config.eps_decay_steps),
      n_actions_(q_net.n_out) {}

float DqnPolicy::epsilon(std::int64_t env_steps) const {
  if (eps_schedule_ == EpsilonSchedule::exponential) {
    const double eps = eps_start_ * std::pow(static_cast<double>(eps_decay_), static_cast<double>(env_steps));
    return static_cast<float>(std::max<double>(eps, eps_end_));
  }
  if (eps_decay_steps_ == 0) return eps_end_;
  const double progress = std::min(1.0, static_cast<double>(env_steps) / eps_decay_steps_);
  return static_cast<float>(eps_start_ + progress * (eps_end_ - eps_start_));
}

Action DqnPolicy::act(std::span<const float> obs, bool explore, ExplorationState&,
                      std::int64_t env_steps) {
  check_obs(obs);
  std::vector<Action> out;
  act_rows(Eigen::Map<const nn::Matrix>(obs.data(), 1, obs_dim()), explore, env_steps, {}, out);
  return out.front();
}

void DqnPolicy::act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                         std::span<ExplorationState>, std::vector<Action>& out) {
  const float eps = epsilon(env_steps);
  const nn::ConstMatrixMap q = net_.forward(obs);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    if (explore && std::uniform_real_distribution<float>(0.0f, 1.0f)(rng_) < eps) {
      out.push_back({std::uniform_int_distribution<int>(0, n_actions_ - 1)(rng_), {}});
    } else {
      Eigen::Index best = 0;
      q.row(i).maxCoeff(&best);
      out.push_back({static_cast<int>(best), {}});
    }
  }
}

DdpgPolicy::DdpgPolicy(const nn::MlpSpec& actor, const DdpgConfig& config, const ActionSpace& space,
                       std::uint64_t seed)
    : Policy(actor, seed),
      box_(space),
      noise_kind_(config.noise),
      noise_sigma_(config.noise_sigma),
      ou_theta_(config.ou_theta),
      ou_dt_(config.ou_dt),
      learning_starts_(config.learning_starts) {}

void DdpgPolicy::begin_episode(ExplorationState& stream) const {
  stream.ou_noise.assign(box_.low.size(), 0.0f);
}

Action DdpgPolicy::random_action() {
  Action action;
  for (Eigen::Index j = 0; j < box_.low.size(); ++j) {
    action.continuous.push_back(std::uniform_real_distribution<float>(box_.low[j], box_.high[j])(rng_));
  }
  return action;
}

float DdpgPolicy::noise(int j, ExplorationState* stream) {
  const float sigma = noise_scale(j);
  const float z = std::normal_distribution<float>(0.0f, 1.0f)(rng_);
  if (noise_kind_ == NoiseKind::gaussian || stream == nullptr) return sigma * z;
  float& x = stream->ou_noise[j];
  x += ou_theta_ * (0.0f - x) * ou_dt_ + sigma * std::sqrt(ou_dt_) * z;
  return x;
}

Action DdpgPolicy::noisy_action(const nn::ConstMatrixMap& u, Eigen::Index row, bool explore,
                                ExplorationState* stream) {
  const bool ou = noise_kind_ == NoiseKind::ornstein_uhlenbeck;
  if (explore && ou && stream != nullptr && stream->ou_noise.size() != static_cast<std::size_t>(box_.low.size())) {
    begin_episode(*stream);
  }
  Action action;
  for (int j = 0; j < box_.low.size(); ++j) {
    // Never a non-finite action: an actor that is no longer finite (stats: nets_finite)
    // acts at the box's centre, and noise that overflowed is left out.
    float a = box_.center[j] + box_.half_range[j] * u(row, j);
    if (!std::isfinite(a)) a = box_.center[j];
    if (explore) {
      const float noisy = a + noise(j, stream);
      if (std::isfinite(noisy)) a = noisy;
    }
    action.continuous.push_back(std::clamp(a, box_.low[j], box_.high[j]));
  }
  return action;
}

Action DdpgPolicy::act(std::span<const float> obs, bool explore, ExplorationState& stream,
                       std::int64_t env_steps) {
  check_obs(obs);
  if (explore && env_steps < learning_starts_) return random_action();
  const nn::ConstMatrixMap u = net_.forward(Eigen::Map<const nn::Matrix>(obs.data(), 1, obs_dim()));
  return noisy_action(u, 0, explore, &stream);
}

void DdpgPolicy::act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                          std::span<ExplorationState> streams, std::vector<Action>& out) {
  if (explore && env_steps < learning_starts_) {
    for (Eigen::Index i = 0; i < obs.rows(); ++i) out.push_back(random_action());
    return;
  }
  const nn::ConstMatrixMap u = net_.forward(obs);
  for (Eigen::Index i = 0; i < obs.rows(); ++i) {
    out.push_back(noisy_action(u, i, explore, streams.empty() ? nullptr : &streams[i]));
  }
}

}  // namespace tcrl::agents
