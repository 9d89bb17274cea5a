#include "agents/plant_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "agents/state_formats.h"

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

PlantFeatures::PlantFeatures(int obs_dim, const ActionSpace& space, std::vector<int> tariffs, int order)
    : obs_dim_(obs_dim), n_(space.n), continuous_(space.continuous_dim()), order_(order), tariffs_(std::move(tariffs)) {
  if (obs_dim < 1) throw std::invalid_argument("a plant model needs an observation of 1 or more values");
  if (order != 2 && order != 3) {
    throw std::invalid_argument("a plant model's order is 2 or 3, got " + std::to_string(order));
  }
  for (int c : tariffs_) {
    if (c < 0 || c >= obs_dim) {
      throw std::invalid_argument("a plant model's tariff component " + std::to_string(c) + " is not one of the " +
                                  std::to_string(obs_dim) + " observation components");
    }
  }
  if (const double features = count(obs_dim, space, tariffs_.size(), order); features > kMaxFeatures) {
    throw std::invalid_argument("a plant model of " + std::to_string(obs_dim) + " observation values and this action "
                                "space would have " + std::to_string(static_cast<long long>(features)) +
                                " features, more than " + std::to_string(static_cast<int>(kMaxFeatures)));
  }
  base_ = static_cast<int>(count(obs_dim, space, 0, order));
  for (int choice = n_ > 0 ? 0 : -1; choice < std::max(n_, 0); ++choice) {
    const std::vector<int> base = active_base(choice);
    std::vector<int> all = base;
    for (std::size_t t = 1; t <= tariffs_.size(); ++t) {
      for (int f : base) all.push_back(f + base_ * static_cast<int>(t));
    }
    active_.push_back(std::move(all));
  }
  normalization_ = identity();
  normalized_.resize(static_cast<std::size_t>(obs_dim_ + continuous_));
}

PlantFeatures::Normalization PlantFeatures::identity() const {
  return {std::vector<double>(static_cast<std::size_t>(obs_dim_), 0.0),
          std::vector<double>(static_cast<std::size_t>(obs_dim_), 1.0),
          std::vector<double>(static_cast<std::size_t>(continuous_), 0.0),
          std::vector<double>(static_cast<std::size_t>(continuous_), 1.0)};
}

PlantFeatures::Normalization PlantFeatures::by_box(int obs_dim, const ActionSpace& space) {
  Normalization out{std::vector<double>(static_cast<std::size_t>(obs_dim), 0.0),
                    std::vector<double>(static_cast<std::size_t>(obs_dim), 1.0), {}, {}};
  for (int j = 0; j < space.continuous_dim(); ++j) {
    const double low = space.low[j], high = space.high[j];
    const double half = (high - low) / 2.0;
    out.action_offset.push_back(low + half);
    out.action_inverse_scale.push_back(half > 0.0 && std::isfinite(half) ? 1.0 / half : 1.0);
  }
  return out;
}

void PlantFeatures::set_normalization(Normalization n) {
  if (n.obs_offset.size() != static_cast<std::size_t>(obs_dim_) || n.obs_inverse_scale.size() != n.obs_offset.size() ||
      n.action_offset.size() != static_cast<std::size_t>(continuous_) ||
      n.action_inverse_scale.size() != n.action_offset.size()) {
    throw std::invalid_argument("a plant model's normalisation is not one value per observation and action component");
  }
  for (const auto* values : {&n.obs_offset, &n.obs_inverse_scale, &n.action_offset, &n.action_inverse_scale}) {
    for (double v : *values) {
      if (!std::isfinite(v)) throw std::invalid_argument("a plant model's normalisation holds a value that is not finite");
    }
  }
  for (const auto* scales : {&n.obs_inverse_scale, &n.action_inverse_scale}) {
    for (double v : *scales) {
      if (!(v > 0.0)) throw std::invalid_argument("a plant model's normalisation holds a scale that is not positive");
    }
  }
  normalization_ = std::move(n);
}

double PlantFeatures::count(int obs_dim, const ActionSpace& space, std::size_t tariffs, int order) {
  const double d = obs_dim, u = space.continuous_dim(), e = space.n;
  double base = 1 + d + u + e + d * u + d * e + u * e;
  if (order >= 3) base += 2 * u + d * u * e;
  return base * (1.0 + static_cast<double>(tariffs));
}

// The full layout, block by block: 1 | s (d) | u (c) | e (n) | s*u (i*c+j) | s*e (i*n+choice)
// | u*e (j*n+choice) | order 3: u^2, u^3 (2j, 2j+1) | s*u*e ((i*c+j)*n+choice).
std::vector<int> PlantFeatures::active_base(int choice) const {
  const int d = obs_dim_, c = continuous_, n = n_;
  std::vector<int> out;
  int at = 0;
  for (int k = 0; k < 1 + d + c; ++k) out.push_back(at++);
  if (choice >= 0) out.push_back(at + choice);
  at += n;
  for (int k = 0; k < d * c; ++k) out.push_back(at++);
  if (choice >= 0) {
    for (int i = 0; i < d; ++i) out.push_back(at + i * n + choice);
  }
  at += d * n;
  if (choice >= 0) {
    for (int j = 0; j < c; ++j) out.push_back(at + j * n + choice);
  }
  at += c * n;
  if (order_ >= 3) {
    for (int k = 0; k < 2 * c; ++k) out.push_back(at++);
    if (choice >= 0) {
      for (int k = 0; k < d * c; ++k) out.push_back(at + k * n + choice);
    }
  }
  return out;
}

template <class Value>
int PlantFeatures::base_fill(const Value* raw_obs, const Action& action, double* out) const {
  const int d = obs_dim_, c = continuous_;
  const bool gated = n_ > 0;
  double* obs = normalized_.data();
  double* u = obs + d;
  for (int i = 0; i < d; ++i) obs[i] = normalized(i, raw_obs[i]);
  for (int j = 0; j < c; ++j) {
    u[j] = (action.continuous[j] - normalization_.action_offset[j]) * normalization_.action_inverse_scale[j];
  }
  int at = 0;
  out[at++] = 1.0;
  for (int i = 0; i < d; ++i) out[at++] = obs[i];
  for (int j = 0; j < c; ++j) out[at++] = u[j];
  if (gated) out[at++] = 1.0;
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j < c; ++j) out[at++] = obs[i] * u[j];
  }
  if (gated) {
    for (int i = 0; i < d; ++i) out[at++] = obs[i];
    for (int j = 0; j < c; ++j) out[at++] = u[j];
  }
  if (order_ >= 3) {
    for (int j = 0; j < c; ++j) {
      out[at++] = u[j] * u[j];
      out[at++] = u[j] * u[j] * u[j];
    }
    if (gated) {
      for (int i = 0; i < d; ++i) {
        for (int j = 0; j < c; ++j) out[at++] = obs[i] * u[j];
      }
    }
  }
  return at;
}

void PlantFeatures::check_action(const Action& action) const {
  if (static_cast<int>(action.continuous.size()) != continuous_ || (n_ > 0 && (action.discrete < 0 || action.discrete >= n_))) {
    throw std::invalid_argument("a plant model's features need an action of its space");
  }
}

void PlantFeatures::check(std::span<const float> obs, const Action& action) const {
  if (static_cast<int>(obs.size()) != obs_dim_) {
    throw std::invalid_argument("a plant model's features need an observation of " + std::to_string(obs_dim_) +
                                " values, got " + std::to_string(obs.size()));
  }
  check_action(action);
}

void PlantFeatures::active_fill(std::span<const float> obs, const Action& action, double* out) const {
  check(obs, action);
  const int base = base_fill(obs.data(), action, out);
  for (std::size_t t = 0; t < tariffs_.size(); ++t) {
    const double factor = normalized(tariffs_[t], obs[tariffs_[t]]);
    double* block = out + base * static_cast<int>(t + 1);
    for (int k = 0; k < base; ++k) block[k] = out[k] * factor;
  }
}

void PlantFeatures::fill(std::span<const float> obs, const Action& action, Eigen::Ref<Eigen::VectorXd> out) const {
  check(obs, action);
  const std::vector<int>& where = active(n_ > 0 ? action.discrete : -1);
  std::vector<double> values(where.size());
  active_fill(obs, action, values.data());
  out.setZero();
  for (std::size_t k = 0; k < where.size(); ++k) out(where[k]) = values[k];
}

LinearPlantModel::LinearPlantModel(int obs_dim, const ActionSpace& space, double forgetting, double prior,
                                   std::vector<int> tariffs, int order, int normalize_after)
    : obs_dim_(obs_dim),
      features_(obs_dim, space, std::move(tariffs), order),
      forgetting_(forgetting),
      normalize_after_(normalize_after),
      space_(space) {
  if (normalize_after < 0) throw std::invalid_argument("a plant model's normalize_after is negative");
  features_.set_normalization(PlantFeatures::by_box(obs_dim, space));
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
  if (static_cast<int>(held_.size()) < normalize_after_ && transitions_ == 0) {
    features_.check(obs, action);  // as fitting it would
    held_.push_back({{obs.begin(), obs.end()}, action, reward, {next_obs.begin(), next_obs.end()}});
    if (static_cast<int>(held_.size()) == normalize_after_) normalize_and_learn_held();
    return;
  }
  fit(obs, action, reward, next_obs);
}

void LinearPlantModel::normalize_and_learn_held() {
  PlantFeatures::Normalization n = features_.normalization();
  for (int c = 0; c < obs_dim_; ++c) {
    double sum = 0, squares = 0, size = 0;
    for (const PlantTransition& h : held_) {
      for (float v : {h.obs[c], h.next_obs[c]}) {
        sum += v;
        squares += double(v) * v;
        size = std::max(size, std::abs(double(v)));
      }
    }
    const double count = 2.0 * static_cast<double>(held_.size());
    const double mean = sum / count;
    const double spread = std::sqrt(std::max(0.0, squares / count - mean * mean));
    // A component that barely moved (a flag that stayed off, a price through the night) is
    // scaled by its size, so that its later values are of order 1 too.
    const double scale = spread > 1e-6 * std::max(1.0, size) ? spread : std::max(1.0, size);
    n.obs_offset[c] = mean;
    n.obs_inverse_scale[c] = 1.0 / scale;
  }
  features_.set_normalization(std::move(n));
  std::vector<PlantTransition> held = std::move(held_);
  held_.clear();
  for (const PlantTransition& h : held) fit(h.obs, h.action, h.reward, h.next_obs);
}

void LinearPlantModel::fit(std::span<const float> obs, const Action& action, float reward,
                           std::span<const float> next_obs) {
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
  next.resize(obs.rows(), obs_dim_);
  reward.resize(obs.rows());
  row_.resize(static_cast<std::size_t>(obs_dim_));
  // The rows of each discrete choice together, each with only its choice's features.
  std::vector<std::vector<Eigen::Index>>& groups = rows_of_choice_;
  groups.resize(static_cast<std::size_t>(features_.choices()));
  for (auto& g : groups) g.clear();
  for (Eigen::Index r = 0; r < obs.rows(); ++r) {
    const int choice = actions[static_cast<std::size_t>(r)].discrete;
    if (features_.choices() > 1 && (choice < 0 || choice >= features_.choices())) {
      throw std::invalid_argument("a plant model batch's discrete choice " + std::to_string(choice) +
                                  " is not one of its " + std::to_string(features_.choices()));
    }
    groups[static_cast<std::size_t>(std::max(0, choice))].push_back(r);
  }
  // A tariff with one value over the whole batch (a forecast price, in a planner's
  // rollouts) folds into the coefficients: theta_base + price * theta_tariff.
  const std::vector<int>& tariffs = features_.tariffs();
  bool folded = !tariffs.empty() && obs.rows() > 0;
  for (std::size_t t = 0; folded && t < tariffs.size(); ++t) {
    folded = (obs.col(tariffs[t]).array() == obs(0, tariffs[t])).all();
  }
  const Eigen::Index base = features_.base_size();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::vector<Eigen::Index>& rows = groups[g];
    if (rows.empty()) continue;
    const int choice = static_cast<int>(g);
    const std::vector<int>& where = features_.active(choice);
    const Eigen::Index width = folded ? features_.active_base_count(choice) : static_cast<Eigen::Index>(where.size());
    active_theta_.resize(width, theta_.cols());
    for (Eigen::Index k = 0; k < width; ++k) {
      active_theta_.row(k) = theta_.row(where[k]);
      if (!folded) continue;
      for (std::size_t t = 0; t < tariffs.size(); ++t) {
        active_theta_.row(k) += features_.normalized(tariffs[t], obs(0, tariffs[t])) *
                                theta_.row(where[k] + base * static_cast<Eigen::Index>(t + 1));
      }
    }
    batch_features_.resize(static_cast<Eigen::Index>(rows.size()), width);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const Action& action = actions[static_cast<std::size_t>(rows[k])];
      if (folded) {
        obs_row_.resize(static_cast<std::size_t>(obs_dim_));
        for (int i = 0; i < obs_dim_; ++i) obs_row_[i] = obs(rows[k], i);
        features_.check_action(action);
        features_.active_base_fill(obs_row_.data(), action, batch_features_.row(k).data());
      } else {
        for (int i = 0; i < obs_dim_; ++i) row_[i] = static_cast<float>(obs(rows[k], i));
        features_.active_fill(row_, action, batch_features_.row(k).data());
      }
    }
    batch_out_.noalias() = batch_features_ * active_theta_;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      next.row(rows[k]) = obs.row(rows[k]) + batch_out_.row(k).head(obs_dim_);
      reward(rows[k]) = batch_out_(k, obs_dim_);
    }
  }
}

std::vector<double> LinearPlantModel::one_step_rmse() const {
  std::vector<double> out(squared_error_.size(), 0.0);
  if (error_weight_ <= 0.0) return out;
  for (Eigen::Index i = 0; i < squared_error_.size(); ++i) out[i] = std::sqrt(squared_error_(i) / error_weight_);
  return out;
}

namespace {

// A vector with its size first, each value as f64 (double) or f32 (float).
template <class T>
void write_values(nn::StateWriter& out, const std::vector<T>& values) {
  out.u64(values.size());
  for (T v : values) {
    if constexpr (std::is_same_v<T, float>) out.f32(v);
    else out.f64(v);
  }
}

template <class T>
std::vector<T> read_values(nn::StateReader& in, std::size_t expected, const std::string& what) {
  const std::uint64_t n = in.u64();
  if (n != expected) {
    throw std::runtime_error("checkpoint's plant model " + what + " has " + std::to_string(n) + " values, expected " +
                             std::to_string(expected));
  }
  std::vector<T> values(expected);
  for (T& v : values) {
    if constexpr (std::is_same_v<T, float>) v = in.f32();
    else v = in.f64();
  }
  return values;
}

}  // namespace

void save_transition(nn::StateWriter& out, const PlantTransition& t) {
  write_values(out, t.obs);
  out.i64(t.action.discrete);
  write_values(out, t.action.continuous);
  out.f32(t.reward);
  write_values(out, t.next_obs);
}

PlantTransition load_transition(nn::StateReader& in, int obs_dim, const ActionSpace& space) {
  PlantTransition t;
  t.obs = read_values<float>(in, static_cast<std::size_t>(obs_dim), "transition's observation");
  t.action.discrete = static_cast<int>(in.i64());
  t.action.continuous = read_values<float>(in, static_cast<std::size_t>(space.continuous_dim()), "transition's action");
  t.reward = in.f32();
  t.next_obs = read_values<float>(in, static_cast<std::size_t>(obs_dim), "transition's observation");
  if (space.has_discrete() && (t.action.discrete < 0 || t.action.discrete >= space.n)) {
    throw std::runtime_error("checkpoint's plant transition has a discrete action out of range");
  }
  return t;
}

void LinearPlantModel::save_normalization(nn::StateWriter& out) const {
  const PlantFeatures::Normalization& n = features_.normalization();
  for (const auto* values : {&n.obs_offset, &n.obs_inverse_scale, &n.action_offset, &n.action_inverse_scale}) {
    write_values(out, *values);
  }
}

void LinearPlantModel::load_normalization(nn::StateReader& in) {
  if (in.format() < kFormatModelNormalization) {
    features_.set_normalization(features_.identity());  // what a model of then learned with
    return;
  }
  const auto d = static_cast<std::size_t>(obs_dim_);
  const auto c = features_.normalization().action_offset.size();
  PlantFeatures::Normalization n;
  n.obs_offset = read_values<double>(in, d, "normalisation");
  n.obs_inverse_scale = read_values<double>(in, d, "normalisation");
  n.action_offset = read_values<double>(in, c, "normalisation");
  n.action_inverse_scale = read_values<double>(in, c, "normalisation");
  try {
    features_.set_normalization(std::move(n));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("checkpoint's plant model: ") + e.what());
  }
}

void LinearPlantModel::save_state(nn::StateWriter& out) const {
  write_matrix(out, theta_);
  write_matrix(out, covariance_);
  write_matrix(out, squared_error_);
  out.f64(error_weight_);
  out.i64(transitions_);
  save_normalization(out);
  out.u64(held_.size());
  for (const PlantTransition& h : held_) save_transition(out, h);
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
  load_normalization(in);
  held_.clear();
  if (in.format() < kFormatModelNormalization) return;
  const std::uint64_t n = in.u64();
  if (n >= static_cast<std::uint64_t>(std::max(normalize_after_, 1)) || (n > 0 && transitions_ > 0)) {
    throw std::runtime_error("checkpoint's plant model holds " + std::to_string(n) + " transitions, more than it waits for");
  }
  for (std::uint64_t i = 0; i < n; ++i) held_.push_back(load_transition(in, obs_dim_, space_));
}

void LinearPlantModel::take_coefficients(const LinearPlantModel& from) {
  if (from.theta_.rows() != theta_.rows() || from.theta_.cols() != theta_.cols()) {
    throw std::invalid_argument("a plant model's coefficients are of another shape");
  }
  theta_ = from.theta_;
  transitions_ = from.transitions_;
  features_.set_normalization(from.features_.normalization());
}

void LinearPlantModel::save_coefficients(nn::StateWriter& out) const {
  write_matrix(out, theta_);
  out.i64(transitions_);
  save_normalization(out);
}

void LinearPlantModel::load_coefficients(nn::StateReader& in) {
  read_matrix(in, theta_, "coefficients");
  transitions_ = in.i64();
  if (transitions_ < 0) throw std::runtime_error("checkpoint's plant model counts are negative");
  load_normalization(in);
}

}  // namespace tcrl::agents
