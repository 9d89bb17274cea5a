#include "agents/model_horizon_error.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::agents {

ModelHorizonError::ModelHorizonError(int obs_dim, int horizon, std::vector<int> exogenous)
    : obs_dim_(obs_dim), horizon_(horizon), exogenous_(std::move(exogenous)),
      squared_(static_cast<std::size_t>(obs_dim) + 1, 0.0) {
  if (obs_dim < 1 || horizon < 1) throw std::invalid_argument("a model horizon error needs obs_dim and horizon >= 1");
  for (int c : exogenous_) {
    if (c < 0 || c >= obs_dim) throw std::invalid_argument("exogenous index " + std::to_string(c) + " is out of range");
  }
}

void ModelHorizonError::record(const LinearPlantModel& model, std::span<const float> obs, const Action& action,
                               float reward, std::span<const float> next_obs, bool episode_ends) {
  window_.push_back({{obs.begin(), obs.end()}, action, reward, {next_obs.begin(), next_obs.end()}});
  if (static_cast<int>(window_.size()) == horizon_) {
    measure(model);
    window_.pop_front();
  }
  if (episode_ends) window_.clear();
}

void ModelHorizonError::measure(const LinearPlantModel& model) {
  std::vector<float> state = window_.front().obs;
  double predicted_reward = 0.0, reward = 0.0;
  for (const Step& step : window_) {
    LinearPlantModel::Prediction p = model.predict(state, step.action);
    predicted_reward += p.reward;
    reward += step.reward;
    for (int c : exogenous_) p.next_obs[static_cast<std::size_t>(c)] = step.next_obs[static_cast<std::size_t>(c)];
    state = std::move(p.next_obs);
  }
  std::vector<double> errors(squared_.size());
  for (int c = 0; c < obs_dim_; ++c) {
    errors[static_cast<std::size_t>(c)] = static_cast<double>(state[static_cast<std::size_t>(c)]) -
                                          window_.back().next_obs[static_cast<std::size_t>(c)];
  }
  errors.back() = predicted_reward - reward;
  for (double e : errors) {
    if (!std::isfinite(e)) return;  // a model that diverges over the horizon: the one-step error shows it first
  }
  weight_ = kWindowWeight * weight_ + 1.0;
  for (std::size_t i = 0; i < errors.size(); ++i) squared_[i] = kWindowWeight * squared_[i] + errors[i] * errors[i];
  ++windows_;
}

void ModelHorizonError::restart() {
  window_.clear();
  squared_.assign(squared_.size(), 0.0);
  weight_ = 0.0;
  windows_ = 0;
}

std::vector<double> ModelHorizonError::rmse() const {
  if (windows_ == 0) return {};
  std::vector<double> out;
  for (double s : squared_) out.push_back(std::sqrt(s / weight_));
  return out;
}

}  // namespace tcrl::agents
