#include "agents/plant_model.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::agents {
namespace {

void write_matrix(nn::StateWriter& out, const Eigen::MatrixXd& m) {
  out.u64(static_cast<std::uint64_t>(m.rows()));
  out.u64(static_cast<std::uint64_t>(m.cols()));
  for (Eigen::Index i = 0; i < m.size(); ++i) out.f64(m.data()[i]);
}

void read_matrix(nn::StateReader& in, Eigen::MatrixXd& m, const std::string& what) {
  const std::uint64_t rows = in.u64(), cols = in.u64();
  if (rows != static_cast<std::uint64_t>(m.rows()) || cols != static_cast<std::uint64_t>(m.cols())) {
    throw std::runtime_error("checkpoint's plant model " + what + " is " + std::to_string(rows) + "x" +
                             std::to_string(cols) + ", expected " + std::to_string(m.rows()) + "x" +
                             std::to_string(m.cols()));
  }
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = in.f64();
}

}  // namespace

PlantFeatures::PlantFeatures(int obs_dim, const ActionSpace& space, std::vector<int> tariffs)
    : obs_dim_(obs_dim), n_(space.n), continuous_(space.continuous_dim()), tariffs_(std::move(tariffs)) {
  if (obs_dim < 1) throw std::invalid_argument("a plant model needs an observation of 1 or more values");
  for (int c : tariffs_) {
    if (c < 0 || c >= obs_dim) {
      throw std::invalid_argument("a plant model's tariff component " + std::to_string(c) + " is not one of the " +
                                  std::to_string(obs_dim) + " observation components");
    }
  }
  if (const double features = count(obs_dim, space, tariffs_.size()); features > kMaxFeatures) {
    throw std::invalid_argument("a plant model of " + std::to_string(obs_dim) + " observation values and this action "
                                "space would have " + std::to_string(static_cast<long long>(features)) +
                                " features, more than " + std::to_string(static_cast<int>(kMaxFeatures)));
  }
  base_ = 1 + obs_dim_ + continuous_ + n_ + obs_dim_ * continuous_ + obs_dim_ * n_ + continuous_ * n_;
}

double PlantFeatures::count(int obs_dim, const ActionSpace& space, std::size_t tariffs) {
  const double d = obs_dim, u = space.continuous_dim(), e = space.n;
  return (1 + d + u + e + d * u + d * e + u * e) * (1.0 + static_cast<double>(tariffs));
}

void PlantFeatures::fill(std::span<const float> obs, const Action& action, Eigen::Ref<Eigen::VectorXd> out) const {
  if (static_cast<int>(obs.size()) != obs_dim_ || static_cast<int>(action.continuous.size()) != continuous_ ||
      (n_ > 0 && (action.discrete < 0 || action.discrete >= n_))) {
    throw std::invalid_argument("a plant model's features need an observation of " + std::to_string(obs_dim_) +
                                " values and an action of its space");
  }
  out.setZero();
  int at = 0;
  out(at++) = 1.0;
  for (int i = 0; i < obs_dim_; ++i) out(at++) = obs[i];
  for (int j = 0; j < continuous_; ++j) out(at++) = action.continuous[j];
  const int choice = n_ > 0 ? action.discrete : -1;
  if (choice >= 0) out(at + choice) = 1.0;
  at += n_;
  for (int i = 0; i < obs_dim_; ++i) {
    for (int j = 0; j < continuous_; ++j) out(at++) = double(obs[i]) * action.continuous[j];
  }
  if (choice >= 0) {
    for (int i = 0; i < obs_dim_; ++i) out(at + i * n_ + choice) = obs[i];
  }
  at += obs_dim_ * n_;
  if (choice >= 0) {
    for (int j = 0; j < continuous_; ++j) out(at + j * n_ + choice) = action.continuous[j];
  }
  for (std::size_t t = 0; t < tariffs_.size(); ++t) {
    out.segment(base_ * static_cast<Eigen::Index>(t + 1), base_) = out.head(base_) * double(obs[tariffs_[t]]);
  }
}

LinearPlantModel::LinearPlantModel(int obs_dim, const ActionSpace& space, double forgetting, double prior,
                                   std::vector<int> tariffs)
    : obs_dim_(obs_dim), features_(obs_dim, space, std::move(tariffs)), forgetting_(forgetting) {
  if (!(forgetting > 0.0 && forgetting <= 1.0)) {
    throw std::invalid_argument("a plant model's forgetting factor must be in (0, 1], got " + std::to_string(forgetting));
  }
  if (!(prior > 0.0 && std::isfinite(prior))) {
    throw std::invalid_argument("a plant model's prior covariance must be positive, got " + std::to_string(prior));
  }
  const int f = features_.size();
  theta_ = Eigen::MatrixXd::Zero(f, obs_dim + 1);
  covariance_ = prior * Eigen::MatrixXd::Identity(f, f);
  squared_error_ = Eigen::VectorXd::Zero(obs_dim + 1);
  phi_.resize(f);
}

void LinearPlantModel::learn(std::span<const float> obs, const Action& action, float reward,
                             std::span<const float> next_obs) {
  if (static_cast<int>(next_obs.size()) != obs_dim_) {
    throw std::invalid_argument("next_obs has " + std::to_string(next_obs.size()) + " values, expected " +
                                std::to_string(obs_dim_));
  }
  features_.fill(obs, action, phi_);
  Eigen::VectorXd target(obs_dim_ + 1);
  for (int i = 0; i < obs_dim_; ++i) target(i) = double(next_obs[i]) - obs[i];
  target(obs_dim_) = reward;
  const Eigen::VectorXd error = target - theta_.transpose() * phi_;  // before learning from it
  squared_error_ = forgetting_ * squared_error_ + error.cwiseProduct(error);
  error_weight_ = forgetting_ * error_weight_ + 1.0;
  // Recursive least squares: the gain, the coefficients, then the covariance.
  const Eigen::VectorXd p_phi = covariance_ * phi_;
  const double denominator = forgetting_ + phi_.dot(p_phi);
  const Eigen::VectorXd gain = p_phi / denominator;
  theta_.noalias() += gain * error.transpose();
  covariance_.noalias() -= gain * p_phi.transpose();
  covariance_ /= forgetting_;
  covariance_ = 0.5 * (covariance_ + covariance_.transpose()).eval();  // kept symmetric against rounding
  ++transitions_;
}

LinearPlantModel::Prediction LinearPlantModel::predict(std::span<const float> obs, const Action& action) const {
  features_.fill(obs, action, phi_);
  const Eigen::VectorXd out = theta_.transpose() * phi_;
  Prediction p;
  p.next_obs.resize(obs_dim_);
  for (int i = 0; i < obs_dim_; ++i) p.next_obs[i] = static_cast<float>(obs[i] + out(i));
  p.reward = static_cast<float>(out(obs_dim_));
  return p;
}

void LinearPlantModel::predict_batch(const Eigen::MatrixXd& obs, const std::vector<Action>& actions,
                                     Eigen::MatrixXd& next, Eigen::VectorXd& reward) const {
  if (obs.cols() != obs_dim_ || static_cast<std::size_t>(obs.rows()) != actions.size()) {
    throw std::invalid_argument("a plant model batch needs one action per row of " + std::to_string(obs_dim_) +
                                " values");
  }
  batch_features_.resize(obs.rows(), features_.size());
  row_.resize(static_cast<std::size_t>(obs_dim_));
  for (Eigen::Index r = 0; r < obs.rows(); ++r) {
    for (int i = 0; i < obs_dim_; ++i) row_[i] = static_cast<float>(obs(r, i));
    features_.fill(row_, actions[static_cast<std::size_t>(r)], batch_features_.row(r).transpose());
  }
  batch_out_.noalias() = batch_features_ * theta_;
  next = obs + batch_out_.leftCols(obs_dim_);
  reward = batch_out_.col(obs_dim_);
}

std::vector<double> LinearPlantModel::one_step_rmse() const {
  std::vector<double> out(squared_error_.size(), 0.0);
  if (error_weight_ <= 0.0) return out;
  for (Eigen::Index i = 0; i < squared_error_.size(); ++i) out[i] = std::sqrt(squared_error_(i) / error_weight_);
  return out;
}

void LinearPlantModel::save_state(nn::StateWriter& out) const {
  write_matrix(out, theta_);
  write_matrix(out, covariance_);
  write_matrix(out, squared_error_);
  out.f64(error_weight_);
  out.i64(transitions_);
}

void LinearPlantModel::load_state(nn::StateReader& in) {
  read_matrix(in, theta_, "coefficients");
  read_matrix(in, covariance_, "covariance");
  Eigen::MatrixXd errors = squared_error_;
  read_matrix(in, errors, "error sums");
  squared_error_ = errors;
  error_weight_ = in.f64();
  transitions_ = in.i64();
  if (transitions_ < 0 || !(error_weight_ >= 0.0)) throw std::runtime_error("checkpoint's plant model counts are negative");
}

void LinearPlantModel::take_coefficients(const LinearPlantModel& from) {
  if (from.theta_.rows() != theta_.rows() || from.theta_.cols() != theta_.cols()) {
    throw std::invalid_argument("a plant model's coefficients are of another shape");
  }
  theta_ = from.theta_;
  transitions_ = from.transitions_;
}

void LinearPlantModel::save_coefficients(nn::StateWriter& out) const {
  write_matrix(out, theta_);
  out.i64(transitions_);
}

void LinearPlantModel::load_coefficients(nn::StateReader& in) {
  read_matrix(in, theta_, "coefficients");
  transitions_ = in.i64();
  if (transitions_ < 0) throw std::runtime_error("checkpoint's plant model counts are negative");
}

}  // namespace tcrl::agents
