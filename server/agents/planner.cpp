#include "agents/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "agents/value_sequence.h"

namespace tcrl::agents {
namespace {

// One step's sampling distribution.
struct StepDistribution {
  std::vector<double> probability;  // of each discrete choice
  std::vector<double> mean, sigma;  // of each continuous value
};

}  // namespace

CemPlanner::CemPlanner(const ActionSpace& space, const PlannerSettings& settings, std::uint64_t seed)
    : space_(space), settings_(settings), rng_(seed) {
  check_settings(space, settings);
}

void CemPlanner::retune(const PlannerSettings& s) {
  const PlannerSettings& now = settings_;
  if (s.horizon != now.horizon || s.samples != now.samples || s.block != now.block ||
      s.refine_sweeps != now.refine_sweeps || s.value_states != now.value_states || s.value_levels != now.value_levels) {
    throw std::invalid_argument("a planner's horizon, samples, block, refine_sweeps, value_states and value_levels "
                                "size its buffers: they cannot change");
  }
  check_settings(space_, s);
  settings_ = s;
}

void CemPlanner::check_settings(const ActionSpace& space, const PlannerSettings& s) {
  if (s.horizon < 1 || s.samples < 2 || s.iterations < 1 || s.elites < 1 || s.elites > s.samples ||
      !(s.sigma > 0) || !(s.min_sigma >= 0) || !(s.min_probability >= 0 && s.min_probability * std::max(1, space.n) < 1) ||
      s.block < 1 || !(s.warm_probability >= 0 && s.warm_probability <= 1) || s.refine_sweeps < 0 ||
      s.value_states < 0 || s.value_states > s.samples || s.value_levels < 2) {
    throw std::invalid_argument("planner settings out of range: horizon >= 1, samples >= 2, 1 <= elites <= samples, "
                                "iterations >= 1, sigma > 0, min_sigma >= 0, min_probability in [0, 1/n), block >= 1, "
                                "warm_probability in [0, 1], refine_sweeps >= 0, 0 <= value_states <= samples, "
                                "value_levels >= 2");
  }
}

namespace {

// The variants a refining sweep tries per block (CemPlanner::refine).
int variants_per_block(const ActionSpace& space) {
  const int n = space.n, dims = space.continuous_dim();
  int variants = std::max(n - 1, 0) + 4 * dims;
  if (dims >= 2) variants += 2 * std::max(n, 1);
  else if (dims == 1 && n >= 2) variants += 2 * (n - 1);
  return variants;
}

}  // namespace

int CemPlanner::max_sequences(const ActionSpace& space, const PlannerSettings& s) {
  const int value_rows = s.value_states * value_grid_size(space, s.value_levels);
  if (s.refine_sweeps == 0) return std::max(s.samples, value_rows);
  const int blocks = (s.horizon + s.block - 1) / s.block;
  return std::max({s.samples, value_rows, blocks * variants_per_block(space)});
}

void CemPlanner::check(const PlanningModel& model, const PlanRequest& r) const {
  if (static_cast<int>(r.obs.size()) != model.obs_dim()) {
    throw std::invalid_argument("the plan's observation has " + std::to_string(r.obs.size()) + " values, expected " +
                                std::to_string(model.obs_dim()));
  }
  if (r.horizon < 1 || r.horizon > settings_.horizon) {
    throw std::invalid_argument("a plan's horizon is 1 to " + std::to_string(settings_.horizon) + " steps, got " +
                                std::to_string(r.horizon));
  }
  for (int c : r.exogenous) {
    if (c < 0 || c >= model.obs_dim()) throw std::invalid_argument("an exogenous component is out of range");
  }
  if (!r.exogenous.empty()) {
    if (static_cast<int>(r.forecast.size()) < r.horizon - 1) {
      throw std::invalid_argument("the forecast has " + std::to_string(r.forecast.size()) + " rows, the plan needs " +
                                  std::to_string(r.horizon - 1));
    }
    for (const auto& row : r.forecast) {
      if (row.size() != r.exogenous.size()) throw std::invalid_argument("a forecast row is not one value per component");
    }
  }
  if (static_cast<int>(r.candidates.size()) > settings_.samples) {
    throw std::invalid_argument("more candidate plans than samples");
  }
}

void CemPlanner::roll_out(const PlanningModel& model, const PlanRequest& r, int horizon, int n,
                          std::vector<Eigen::MatrixXd>* visited, int first_visited, int visited_rows,
                          std::vector<double>* before) {
  const int d = model.obs_dim();
  obs_.resize(n, d);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) obs_(i, j) = r.obs[j];
  }
  returns_ = Eigen::VectorXd::Zero(n);
  step_actions_.resize(static_cast<std::size_t>(n));
  if (visited) visited->resize(static_cast<std::size_t>(horizon));
  if (before) before->resize(static_cast<std::size_t>(horizon));
  for (int k = 0; k < horizon; ++k) {
    if (visited) (*visited)[k] = obs_.middleRows(first_visited, visited_rows);
    if (before) (*before)[k] = returns_(0);
    for (int i = 0; i < n; ++i) step_actions_[i] = sequences_[i][k];
    predict_step(model, r, k, obs_, step_actions_, next_, reward_);
    returns_ += reward_;
    obs_.swap(next_);
  }
}

void predict_step(const PlanningModel& model, const PlanRequest& r, int k, const Eigen::MatrixXd& start,
                  const std::vector<Action>& actions, Eigen::MatrixXd& next, Eigen::VectorXd& reward) {
  model.predict_batch(start, actions, next, reward);
  if (r.known_reward) r.known_reward(start, next, reward);
  if (k + 1 < r.horizon && !r.exogenous.empty()) {
    const std::vector<float>& known = r.forecast[static_cast<std::size_t>(k)];
    for (std::size_t c = 0; c < r.exogenous.size(); ++c) next.col(r.exogenous[c]).setConstant(known[c]);
  }
}

void CemPlanner::roll_out_tails(const PlanningModel& model, const PlanRequest& r, std::span<const int> blocks) {
  const int d = model.obs_dim(), n = static_cast<int>(blocks.size());
  const auto start = [&](int i) { return static_cast<std::size_t>(blocks[i] * settings_.block); };
  obs_.resize(n, d);
  returns_.resize(n);
  for (int i = 0; i < n; ++i) {
    obs_.row(i) = along_states_[start(i)].row(0);
    returns_(i) = along_before_[start(i)];
  }
  int active = 0;
  for (int k = 0; k < r.horizon; ++k) {
    while (active < n && static_cast<int>(start(active)) <= k) ++active;  // the rows changed from this step or before
    if (active == 0) continue;
    tail_obs_ = obs_.topRows(active);
    step_actions_.resize(static_cast<std::size_t>(active));
    for (int i = 0; i < active; ++i) step_actions_[i] = sequences_[i][k];
    predict_step(model, r, k, tail_obs_, step_actions_, next_, reward_);
    returns_.head(active) += reward_;
    obs_.topRows(active) = next_;
  }
}

Plan CemPlanner::plan(const PlanningModel& model, const PlanRequest& r) {
  check(model, r);
  const int horizon = r.horizon, n = settings_.samples, dims = space_.continuous_dim();
  const int block = settings_.block, blocks = (horizon + block - 1) / block;
  std::vector<StepDistribution> dist(static_cast<std::size_t>(blocks));  // one per block of steps
  for (int k = 0; k < blocks; ++k) {
    StepDistribution& s = dist[k];
    s.probability.assign(static_cast<std::size_t>(space_.n), space_.n > 0 ? 1.0 / space_.n : 0.0);
    for (int j = 0; j < dims; ++j) {
      const double half = 0.5 * (space_.high[j] - space_.low[j]);
      s.mean.push_back(0.5 * (space_.high[j] + space_.low[j]));
      s.sigma.push_back(settings_.sigma * half);
    }
  }
  // The first candidate (the last plan shifted, when the caller has one) centres the first draw.
  if (!r.candidates.empty()) {
    const auto& warm = r.candidates.front();
    for (int k = 0; k < blocks && k * block < static_cast<int>(warm.size()); ++k) {
      const Action& a = warm[static_cast<std::size_t>(k * block)];
      for (int j = 0; j < dims; ++j) dist[k].mean[j] = a.continuous.at(j);
      if (space_.n > 1 && a.discrete >= 0 && a.discrete < space_.n) {
        const double rest = (1.0 - settings_.warm_probability) / (space_.n - 1);
        std::fill(dist[k].probability.begin(), dist[k].probability.end(), rest);
        dist[k].probability[a.discrete] = settings_.warm_probability;
      }
    }
  }
  // Every action of the first n sequences is written below; their storage is reused.
  if (sequences_.size() < static_cast<std::size_t>(n)) sequences_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) sequences_[static_cast<std::size_t>(i)].resize(static_cast<std::size_t>(horizon));
  Plan best;
  best.value = -std::numeric_limits<double>::infinity();
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<int> order(static_cast<std::size_t>(n));
  std::vector<std::discrete_distribution<int>> choices(static_cast<std::size_t>(blocks));
  std::vector<std::vector<Action>> candidates = r.candidates;  // the value plan joins them after the first iteration
  for (int it = 0; it < settings_.iterations; ++it) {
    if (space_.n > 0) {  // each block's distribution is built once per refit, not once per draw
      for (int b = 0; b < blocks; ++b) {
        choices[b] = std::discrete_distribution<int>(dist[b].probability.begin(), dist[b].probability.end());
      }
    }
    for (int i = 0; i < n; ++i) {
      auto& seq = sequences_[i];
      const bool candidate = i < static_cast<int>(candidates.size());
      for (int k = 0; k < horizon; ++k) {
        Action& a = seq[k];
        if (candidate && k < static_cast<int>(candidates[i].size())) {
          a = candidates[i][k];
          continue;
        }
        if (k % block != 0) {  // held from the block's first step
          a = seq[k - 1];
          continue;
        }
        const StepDistribution& s = dist[k / block];
        a.discrete = space_.n > 0 ? choices[k / block](rng_) : -1;
        a.continuous.resize(static_cast<std::size_t>(dims));
        for (int j = 0; j < dims; ++j) {
          a.continuous[j] = static_cast<float>(
              std::clamp(s.mean[j] + s.sigma[j] * normal(rng_), double(space_.low[j]), double(space_.high[j])));
        }
      }
    }
    // The value plan fits the states of the first iteration's sampled rollouts (the widest).
    const int first_sampled = std::min(static_cast<int>(candidates.size()), n - settings_.value_states);
    const bool value_plan = it == 0 && settings_.value_states > 0 && horizon > 1;
    roll_out(model, r, horizon, n, value_plan ? &visited_ : nullptr, first_sampled, settings_.value_states);
    // A rollout a model drove to inf or NaN ranks last, and the sort stays well defined.
    for (Eigen::Index i = 0; i < returns_.size(); ++i) {
      if (!std::isfinite(returns_(i))) returns_(i) = -std::numeric_limits<double>::infinity();
    }
    std::iota(order.begin(), order.end(), 0);
    const int elites = settings_.elites;
    std::partial_sort(order.begin(), order.begin() + elites, order.end(),
                      [&](int a, int b) { return returns_(a) > returns_(b); });
    if (returns_(order[0]) > best.value || best.actions.empty()) {  // some plan, even when none is finite
      best.value = returns_(order[0]);
      best.actions = sequences_[order[0]];
    }
    if (value_plan) add_value_plan(model, r, best, candidates);
    for (int b = 0; b < blocks; ++b) {
      StepDistribution& s = dist[b];
      const int k = b * block;  // the block's first step: what its samples drew
      if (space_.n > 0) {
        std::vector<double> count(static_cast<std::size_t>(space_.n), 0.0);
        for (int e = 0; e < elites; ++e) count[sequences_[order[e]][k].discrete] += 1.0;
        const double floor = settings_.min_probability;
        for (int c = 0; c < space_.n; ++c) s.probability[c] = floor + (1.0 - floor * space_.n) * count[c] / elites;
      }
      for (int j = 0; j < dims; ++j) {
        double mean = 0, sq = 0;
        for (int e = 0; e < elites; ++e) mean += sequences_[order[e]][k].continuous[j];
        mean /= elites;
        for (int e = 0; e < elites; ++e) sq += std::pow(sequences_[order[e]][k].continuous[j] - mean, 2);
        const double half = 0.5 * (space_.high[j] - space_.low[j]);
        s.mean[j] = mean;
        s.sigma[j] = std::max(std::sqrt(sq / elites), settings_.min_sigma * half);
      }
    }
  }
  refine(model, r, best);
  return best;
}

void CemPlanner::add_value_plan(const PlanningModel& model, const PlanRequest& r, Plan& best,
                                std::vector<std::vector<Action>>& candidates) {
  std::vector<Action> by_value = value_sequence(model, r, space_, visited_, settings_.value_levels);
  // Rolled out alone in the first sequence's place, which the refit below still reads.
  std::swap(sequences_[0], by_value);
  roll_out(model, r, r.horizon, 1);
  std::swap(sequences_[0], by_value);
  if (std::isfinite(returns_(0)) && returns_(0) > best.value) best.value = returns_(0), best.actions = by_value;
  if (static_cast<int>(candidates.size()) < settings_.samples) candidates.push_back(std::move(by_value));
}

void CemPlanner::refine(const PlanningModel& model, const PlanRequest& r, Plan& best) {
  const int horizon = r.horizon, dims = space_.continuous_dim(), block = settings_.block;
  const int blocks = (horizon + block - 1) / block;
  const auto block_end = [&](int b) { return std::min(horizon, (b + 1) * block); };  // past its last step
  double step = 0.25;  // in half-ranges
  for (int sweep = 0; sweep < settings_.refine_sweeps; ++sweep) {
    // The best sequence's states and returns, from which each variant's tail is rolled out.
    sequences_[0] = best.actions;
    roll_out(model, r, horizon, 1, &along_states_, 0, 1, &along_before_);
    // Every variant changes one block of the best sequence (written over the sequences
    // kept from earlier, whose storage is reused).
    int variants = 0;
    std::vector<int> variant_block;
    const auto add = [&](int b, auto change) {
      if (variants == static_cast<int>(sequences_.size())) sequences_.emplace_back();
      std::vector<Action>& seq = sequences_[static_cast<std::size_t>(variants++)];
      seq = best.actions;
      for (int k = b * block; k < block_end(b); ++k) change(seq[k]);
      variant_block.push_back(b);
    };
    for (int b = 0; b < blocks; ++b) {
      const Action& first = best.actions[static_cast<std::size_t>(b * block)];
      // All continuous values moved together by the step, up or down, with each choice.
      const auto moved = [&](double sign) {
        std::vector<float> values(first.continuous.size());
        for (int j = 0; j < dims; ++j) {
          const double lo = space_.low[j], hi = space_.high[j];
          values[j] = static_cast<float>(std::clamp(first.continuous[j] + sign * step * 0.5 * (hi - lo), lo, hi));
        }
        return values;
      };
      for (int c = 0; c < space_.n; ++c) {
        if (c != first.discrete) add(b, [c](Action& a) { a.discrete = c; });
      }
      for (int j = 0; j < dims; ++j) {
        const double lo = space_.low[j], hi = space_.high[j], d = step * 0.5 * (hi - lo), x = first.continuous[j];
        for (double v : {lo, hi, std::max(lo, x - d), std::min(hi, x + d)}) {
          add(b, [j, v](Action& a) { a.continuous[j] = static_cast<float>(v); });
        }
      }
      if (dims == 0 || (dims < 2 && space_.n < 2)) continue;  // nothing more moves together
      for (double sign : {-1.0, 1.0}) {
        const std::vector<float> values = moved(sign);
        for (int c = 0; c < std::max(space_.n, 1); ++c) {
          if (dims < 2 && c == first.discrete) continue;  // a single value's move is above
          add(b, [&values, c, n = space_.n](Action& a) {
            if (n > 0) a.discrete = c;
            a.continuous = values;
          });
        }
      }
    }
    if (variants != blocks * variants_per_block(space_)) {  // max_sequences counts on it
      throw std::logic_error("a refining sweep tried another number of variants than variants_per_block says");
    }
    roll_out_tails(model, r, variant_block);
    std::vector<int> best_of_block(static_cast<std::size_t>(blocks), -1);
    std::vector<double> value_of_block(static_cast<std::size_t>(blocks), best.value);
    int best_single = -1;
    double best_single_value = best.value;
    for (int i = 0; i < variants; ++i) {
      const double v = returns_(i);
      if (!std::isfinite(v)) continue;
      const int b = variant_block[i];
      if (v > value_of_block[b]) value_of_block[b] = v, best_of_block[b] = i;
      if (v > best_single_value) best_single_value = v, best_single = i;
    }
    if (best_single < 0) {  // a local optimum at this step size: a finer one
      step *= 0.5;
      continue;
    }
    // Every block's best change together, when the model says that beats the best single one.
    std::vector<Action> combined = best.actions;
    for (int b = 0; b < blocks; ++b) {
      if (best_of_block[b] < 0) continue;
      for (int k = b * block; k < block_end(b); ++k) combined[k] = sequences_[best_of_block[b]][k];
    }
    std::swap(sequences_[0], combined);  // combined holds the first variant now
    const std::vector<Action>& single = best_single == 0 ? combined : sequences_[static_cast<std::size_t>(best_single)];
    roll_out(model, r, horizon, 1);
    if (std::isfinite(returns_(0)) && returns_(0) > best_single_value) {
      best.value = returns_(0);
      best.actions = sequences_[0];
    } else {
      best.value = best_single_value;
      best.actions = single;
    }
  }
}

}  // namespace tcrl::agents
