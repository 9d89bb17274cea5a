#include "agents/exploration.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace tcrl::agents {

EpsilonGreedy::EpsilonGreedy(const DqnConfig& config, int n_actions)
    : schedule_(config.eps_schedule),
      start_(config.eps_start),
      end_(config.eps_end),
      decay_(config.eps_decay),
      decay_steps_(config.eps_decay_steps),
      n_actions_(n_actions) {}

float EpsilonGreedy::epsilon(std::int64_t env_steps) const {
  if (schedule_ == EpsilonSchedule::exponential) {
    const double eps = start_ * std::pow(static_cast<double>(decay_), static_cast<double>(env_steps));
    return static_cast<float>(std::max<double>(eps, end_));
  }
  if (decay_steps_ == 0) return end_;
  const double progress = std::min(1.0, static_cast<double>(env_steps) / decay_steps_);
  return static_cast<float>(start_ + progress * (end_ - start_));
}

int EpsilonGreedy::choose(const nn::ConstMatrixMap& q, Eigen::Index row, bool explore, float eps, nn::Rng& rng) const {
  if (explore && std::uniform_real_distribution<float>(0.0f, 1.0f)(rng) < eps) {
    return std::uniform_int_distribution<int>(0, n_actions_ - 1)(rng);
  }
  return greedy(q, row);
}

int EpsilonGreedy::greedy(const nn::ConstMatrixMap& q, Eigen::Index row) {
  Eigen::Index best = 0;
  q.row(row).maxCoeff(&best);
  return static_cast<int>(best);
}

BoxNoise::BoxNoise(const DdpgConfig& config, const ActionSpace& space)
    : box_(space),
      kind_(config.noise),
      sigma_(config.noise_sigma),
      ou_theta_(config.ou_theta),
      ou_dt_(config.ou_dt),
      learning_starts_(config.learning_starts) {}

Action BoxNoise::uniform_action(nn::Rng& rng) const {
  Action action;
  for (Eigen::Index j = 0; j < box_.low.size(); ++j) {
    action.continuous.push_back(std::uniform_real_distribution<float>(box_.low[j], box_.high[j])(rng));
  }
  return action;
}

void BoxNoise::begin_episode(ExplorationState& stream) const { stream.ou_noise.assign(box_.low.size(), 0.0f); }

void BoxNoise::perturb(std::vector<float>& action, nn::Rng& rng, ExplorationState* stream) const {
  const bool ou = kind_ == NoiseKind::ornstein_uhlenbeck && stream != nullptr;
  if (ou && stream->ou_noise.size() != action.size()) begin_episode(*stream);
  for (std::size_t j = 0; j < action.size(); ++j) {
    const float sigma = scale(static_cast<int>(j));
    const float z = std::normal_distribution<float>(0.0f, 1.0f)(rng);
    float noise = sigma * z;
    if (ou) {
      float& x = stream->ou_noise[j];
      x += ou_theta_ * (0.0f - x) * ou_dt_ + sigma * std::sqrt(ou_dt_) * z;
      noise = x;
    }
    const float noisy = action[j] + noise;
    if (std::isfinite(noisy)) action[j] = noisy;
  }
}

}  // namespace tcrl::agents
