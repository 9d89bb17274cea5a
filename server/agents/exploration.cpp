#include "agents/exploration.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace tcrl::agents {

namespace {

// Env steps since a schedule's start; none before it.
double steps_since(std::int64_t env_steps, std::int64_t from) {
  return static_cast<double>(std::max<std::int64_t>(0, env_steps - from));
}

// start moving linearly to end over decay_steps steps; end at once when decay_steps is 0.
float linear(float start, float end, int decay_steps, double steps) {
  if (decay_steps == 0) return end;
  const double progress = std::min(1.0, steps / decay_steps);
  return static_cast<float>(start + progress * (end - start));
}

}  // namespace

EpsilonGreedy::EpsilonGreedy(const DqnConfig& config, int n_actions, std::int64_t from_env_steps)
    : schedule_(config.eps_schedule),
      start_(config.eps_start),
      end_(config.eps_end),
      decay_(config.eps_decay),
      decay_steps_(config.eps_decay_steps),
      n_actions_(n_actions),
      from_(from_env_steps) {}

float EpsilonGreedy::epsilon(std::int64_t env_steps) const {
  const double steps = steps_since(env_steps, from_);
  if (schedule_ == EpsilonSchedule::exponential) {
    const double eps = start_ * std::pow(static_cast<double>(decay_), steps);
    return static_cast<float>(std::max<double>(eps, end_));
  }
  return linear(start_, end_, decay_steps_, steps);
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

BoxNoise::BoxNoise(const DdpgConfig& config, const ActionSpace& space, std::int64_t from_env_steps)
    : box_(space),
      kind_(config.noise),
      sigma_(config.noise_sigma),
      ou_theta_(config.ou_theta),
      ou_dt_(config.ou_dt),
      sigma_end_(config.noise_sigma_end),
      decay_steps_(config.noise_decay_steps),
      learning_starts_(config.learning_starts),
      from_(from_env_steps) {}

float BoxNoise::sigma(std::int64_t env_steps) const {
  if (!sigma_end_) return sigma_;
  return linear(sigma_, *sigma_end_, decay_steps_, steps_since(env_steps, from_));
}

Action BoxNoise::uniform_action(nn::Rng& rng) const {
  Action action;
  for (Eigen::Index j = 0; j < box_.low.size(); ++j) {
    action.continuous.push_back(std::uniform_real_distribution<float>(box_.low[j], box_.high[j])(rng));
  }
  return action;
}

void BoxNoise::reset(OuNoise& stream) const { stream.position.assign(box_.low.size(), 0.0f); }

void BoxNoise::perturb(std::vector<float>& action, std::int64_t env_steps, nn::Rng& rng,
                       OuNoise* stream) const {
  const bool ou = kind_ == NoiseKind::ornstein_uhlenbeck && stream != nullptr;
  if (ou && stream->position.size() != action.size()) reset(*stream);
  const float half_ranges = sigma(env_steps);
  for (std::size_t j = 0; j < action.size(); ++j) {
    const float sd = half_ranges * box_.half_range[j];
    const float z = std::normal_distribution<float>(0.0f, 1.0f)(rng);
    float noise = sd * z;
    if (ou) {
      float& x = stream->position[j];
      x += ou_theta_ * (0.0f - x) * ou_dt_ + sd * std::sqrt(ou_dt_) * z;
      noise = x;
    }
    const float noisy = action[j] + noise;
    if (std::isfinite(noisy)) action[j] = noisy;
  }
}

}  // namespace tcrl::agents
