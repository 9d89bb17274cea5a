#include "agents/value_sequence.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tcrl::agents {
namespace {

// The action grid (value_grid_size says what it holds).
std::vector<Action> action_grid(const ActionSpace& space, int levels) {
  const int dims = space.continuous_dim();
  std::vector<std::vector<float>> values;
  if (dims > 0 && std::pow(double(levels), dims) <= 64) {
    int combinations = 1;
    for (int j = 0; j < dims; ++j) combinations *= levels;
    for (int c = 0; c < combinations; ++c) {
      std::vector<float> v(static_cast<std::size_t>(dims));
      for (int j = 0, rest = c; j < dims; ++j, rest /= levels) {
        v[j] = space.low[j] + (space.high[j] - space.low[j]) * float(rest % levels) / float(levels - 1);
      }
      values.push_back(std::move(v));
    }
  } else if (dims > 0) {
    std::vector<float> middle(static_cast<std::size_t>(dims));
    for (int j = 0; j < dims; ++j) middle[j] = 0.5f * (space.low[j] + space.high[j]);
    values.push_back(middle);
    for (int j = 0; j < dims; ++j) {
      for (float end : {space.low[j], space.high[j]}) {
        std::vector<float> v = middle;
        v[j] = end;
        values.push_back(std::move(v));
      }
    }
  } else {
    values.emplace_back();
  }
  std::vector<Action> grid;
  for (int c = 0; c < std::max(space.n, 1); ++c) {
    for (const auto& v : values) grid.push_back(Action{space.n > 0 ? c : -1, v});
  }
  return grid;
}

// A quadratic in the standardised components the actions drive, fitted to some states' values.
class QuadraticValue {
 public:
  QuadraticValue() = default;
  QuadraticValue(const Eigen::MatrixXd& states, const Eigen::VectorXd& values, const std::vector<int>& driven) {
    for (int c : driven) {
      const double mean = states.col(c).mean();
      const double spread = std::sqrt((states.col(c).array() - mean).square().mean());
      if (spread > 1e-9) components_.push_back(c), mean_.push_back(mean), inverse_.push_back(1.0 / spread);
    }
    Eigen::MatrixXd phi(states.rows(), size());
    for (Eigen::Index i = 0; i < states.rows(); ++i) {
      fill(states, i);
      phi.row(i) = f_.transpose();
    }
    Eigen::MatrixXd gram = phi.transpose() * phi;
    gram.diagonal().array() += 1e-3 * std::max(1.0, gram.diagonal().maxCoeff());
    coefficients_ = gram.ldlt().solve(phi.transpose() * values);
    fitted_ = coefficients_.allFinite();
  }
  // The value of row i of states (one thread at a time: it writes scratch space).
  double operator()(const Eigen::MatrixXd& states, Eigen::Index i) const {
    if (!fitted_) return 0.0;
    fill(states, i);
    return f_.dot(coefficients_);
  }

 private:
  int size() const {
    const int m = static_cast<int>(components_.size());
    return 1 + m + m * (m + 1) / 2;
  }
  // The features of row i of states, into f_.
  void fill(const Eigen::MatrixXd& states, Eigen::Index i) const {
    const int m = static_cast<int>(components_.size());
    f_.resize(size());
    f_(0) = 1;
    for (int a = 0; a < m; ++a) f_(1 + a) = (states(i, components_[a]) - mean_[a]) * inverse_[a];
    for (int a = 0, at = 1 + m; a < m; ++a) {
      for (int b = a; b < m; ++b) f_(at++) = f_(1 + a) * f_(1 + b);
    }
  }
  std::vector<int> components_;
  std::vector<double> mean_, inverse_;
  Eigen::VectorXd coefficients_;
  mutable Eigen::VectorXd f_;
  bool fitted_ = false;
};

}  // namespace

int value_grid_size(const ActionSpace& space, int levels) {
  return static_cast<int>(action_grid(space, std::max(levels, 2)).size());
}

std::vector<Action> value_sequence(const PlanningModel& model, const PlanRequest& r, const ActionSpace& space,
                                   const std::vector<Eigen::MatrixXd>& visited, int levels) {
  const int horizon = r.horizon, d = model.obs_dim();
  const std::vector<Action> grid = action_grid(space, std::max(levels, 2));
  const int g = static_cast<int>(grid.size());
  std::vector<int> driven;
  for (int c = 0; c < d; ++c) {
    if (std::find(r.exogenous.begin(), r.exogenous.end(), c) == r.exogenous.end()) driven.push_back(c);
  }
  Eigen::MatrixXd start, next;
  Eigen::VectorXd reward;
  std::vector<Action> actions;
  // The best of the grid, by reward plus value_after, from each row of states at step k.
  const auto best_of_grid = [&](const Eigen::MatrixXd& states, int k, const QuadraticValue* value_after,
                                Eigen::VectorXd& best, std::vector<int>& argbest) {
    const Eigen::Index m = states.rows();
    start.resize(m * g, d);
    actions.resize(static_cast<std::size_t>(m * g));
    for (Eigen::Index i = 0; i < m; ++i) {
      for (int a = 0; a < g; ++a) start.row(i * g + a) = states.row(i), actions[i * g + a] = grid[a];
    }
    predict_step(model, r, k, start, actions, next, reward);
    best = Eigen::VectorXd::Constant(m, -std::numeric_limits<double>::infinity());
    argbest.assign(static_cast<std::size_t>(m), 0);
    for (Eigen::Index i = 0; i < m; ++i) {
      for (int a = 0; a < g; ++a) {
        const Eigen::Index row = i * g + a;
        const double q = reward(row) + (value_after ? (*value_after)(next, row) : 0.0);
        if (std::isfinite(q) && q > best(i)) best(i) = q, argbest[i] = a;
      }
    }
  };
  std::vector<QuadraticValue> value(static_cast<std::size_t>(horizon));  // value[k]: at the start of step k
  Eigen::VectorXd best;
  std::vector<int> argbest;
  for (int k = horizon - 1; k >= 1; --k) {
    const Eigen::MatrixXd& states = visited.at(static_cast<std::size_t>(k));
    best_of_grid(states, k, k + 1 < horizon ? &value[k + 1] : nullptr, best, argbest);
    // States whose every action the model drove to inf or NaN drop out of the fit.
    std::vector<Eigen::Index> finite;
    for (Eigen::Index i = 0; i < best.size(); ++i) {
      if (std::isfinite(best(i))) finite.push_back(i);
    }
    Eigen::MatrixXd kept(static_cast<Eigen::Index>(finite.size()), d);
    Eigen::VectorXd values(static_cast<Eigen::Index>(finite.size()));
    for (std::size_t i = 0; i < finite.size(); ++i) kept.row(i) = states.row(finite[i]), values(i) = best(finite[i]);
    if (kept.rows() > 0) value[k] = QuadraticValue(kept, values, driven);
  }
  std::vector<Action> sequence;
  Eigen::MatrixXd state(1, d);
  for (int j = 0; j < d; ++j) state(0, j) = r.obs[j];
  for (int k = 0; k < horizon; ++k) {
    best_of_grid(state, k, k + 1 < horizon ? &value[k + 1] : nullptr, best, argbest);
    sequence.push_back(grid[argbest[0]]);
    const Eigen::MatrixXd after = next.row(argbest[0]);
    state = after;
  }
  return sequence;
}

}  // namespace tcrl::agents
