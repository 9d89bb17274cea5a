#include "agents/planning_policy.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "agents/settings_schema.h"

namespace tcrl::agents {
namespace {

// A stream's last plan.
struct LastPlan final : ActorState {
  std::vector<Action> actions;
};

LastPlan& last_plan_of(ActorState& state) {
  auto* plan = dynamic_cast<LastPlan*>(&state);
  if (plan == nullptr) throw std::logic_error("an actor stream's state was made by another kind of policy");
  return *plan;
}

std::vector<int> indices_of(const std::vector<double>& values, int obs_dim, const std::string& field) {
  std::vector<int> out;
  for (double v : values) {
    if (v >= obs_dim) {
      throw ConfigError(field, field + " holds observation index " + number_text(v) + ", but observations have " +
                                   std::to_string(obs_dim) + " values (indices 0 to " + std::to_string(obs_dim - 1) + ")");
    }
    out.push_back(static_cast<int>(v));
  }
  return out;
}

// The transitions whose observations decide the model's normalisation: the identification's,
// at most a day of 15-minute steps.
int model_normalize_after(const MpcConfig& c) { return std::clamp(c.learning_starts, 1, 96); }

PlannerSettings planner_settings(const MpcConfig& c) {
  PlannerSettings s;
  s.horizon = c.horizon;
  s.samples = c.samples;
  s.iterations = c.iterations;
  s.elites = c.elites;
  s.sigma = c.plan_sigma;
  s.block = c.block;
  s.refine_sweeps = c.refine_sweeps;
  s.value_states = c.value_states;
  s.value_levels = c.value_levels;
  return s;
}

}  // namespace

std::vector<ComfortBand> comfort_bands_of(const MpcConfig& config) {
  std::vector<ComfortBand> bands;
  const auto& b = config.comfort_bands;
  for (std::size_t g = 0; g + 3 < b.size(); g += 4) bands.push_back({static_cast<int>(b[g]), b[g + 1], b[g + 2], b[g + 3]});
  const auto& s = config.scheduled_comfort_bands;
  for (std::size_t g = 0; g + 6 < s.size(); g += 7) {
    bands.push_back({static_cast<int>(s[g]), s[g + 2], s[g + 3], s[g + 6], static_cast<int>(s[g + 1]), s[g + 4], s[g + 5]});
  }
  return bands;
}

namespace {

// Each band narrowed by margin on both sides (to its middle, when narrower than twice the margin).
std::vector<ComfortBand> narrowed(std::vector<ComfortBand> bands, double margin) {
  auto narrow = [margin](double& low, double& high) {
    const double middle = (low + high) / 2.0;
    low = std::min(low + margin, middle);
    high = std::max(high - margin, middle);
  };
  for (ComfortBand& band : bands) {
    narrow(band.low, band.high);
    narrow(band.low_off, band.high_off);
  }
  return bands;
}

// The config, once its model is known to fit: ConfigError (obs_dim) for one too wide.
const MpcConfig& fitting(const MpcConfig& config, int obs_dim, const ActionSpace& space) {
  if (const double features = PlantFeatures::count(obs_dim, space, config.tariffs.size(), config.model_order);
      features > PlantFeatures::kMaxFeatures) {
    throw ConfigError("obs_dim", "mpc's linear model of " + std::to_string(obs_dim) + " observation values, this action "
                                 "space and " + std::to_string(config.tariffs.size()) + " tariffs would have " +
                                 std::to_string(static_cast<long long>(features)) + " features; at most " +
                                 std::to_string(static_cast<int>(PlantFeatures::kMaxFeatures)) +
                                 " fit (fewer observations, action values or tariffs, or model_order 2)");
  }
  return config;
}

}  // namespace

PlanningPolicy::PlanningPolicy(const MpcConfig& config, int obs_dim, const ActionSpace& space, std::uint64_t seed)
    : config_(fitting(config, obs_dim, space)),
      space_(space),
      exogenous_(indices_of(config.exogenous, obs_dim, "exogenous")),
      bands_(narrowed(comfort_bands_of(config), config.comfort_margin)),
      model_(obs_dim, space, config.forgetting, config.model_prior, indices_of(config.tariffs, obs_dim, "tariffs"),
             config.model_order, model_normalize_after(config)),
      planner_(space, planner_settings(config), seed),
      rng_(seed ^ 0x9e3779b97f4a7c15ULL) {
  std::vector<double> band_indices, scheduled;
  for (const ComfortBand& band : bands_) {
    if (band.schedule < 0) {
      band_indices.push_back(band.index);
    } else {
      scheduled.insert(scheduled.end(), {static_cast<double>(band.index), static_cast<double>(band.schedule)});
    }
  }
  indices_of(band_indices, obs_dim, "comfort_bands");
  indices_of(scheduled, obs_dim, "scheduled_comfort_bands");
}

void PlanningPolicy::retune(const MpcConfig& config) {
  if (config.iterations == config_.iterations && config.elites == config_.elites &&
      config.plan_sigma == config_.plan_sigma && config.comfort_margin == config_.comfort_margin &&
      config.explore_probability == config_.explore_probability) {
    return;
  }
  planner_.retune(planner_settings(config));
  config_.iterations = config.iterations;
  config_.elites = config.elites;
  config_.plan_sigma = config.plan_sigma;
  config_.explore_probability = config.explore_probability;
  if (config.comfort_margin != config_.comfort_margin) {
    config_.comfort_margin = config.comfort_margin;
    bands_ = narrowed(comfort_bands_of(config_), config_.comfort_margin);
  }
}

double PlanningPolicy::memory_bytes(const MpcConfig& config, int obs_dim, const ActionSpace& space) {
  const double features = PlantFeatures::count(obs_dim, space, config.tariffs.size(), config.model_order);
  const double sequences = CemPlanner::max_sequences(space, planner_settings(config));
  const double model = features * (obs_dim + 1) * sizeof(double) + features * sequences * sizeof(double);
  const double action = sizeof(Action) + space.continuous_dim() * sizeof(float);
  const double planner = sequences * config.horizon * action + 3.0 * sequences * (obs_dim + 1) * sizeof(double);
  const double value_plan = double(config.value_states) * config.horizon * obs_dim * sizeof(double);
  return model + planner + value_plan;
}

void PlanningPolicy::save_rng(nn::StateWriter& out) const {
  out.rng(rng_);
  out.rng(planner_.rng());
}

void PlanningPolicy::load_rng(nn::StateReader& in) {
  in.rng(rng_);
  in.rng(planner_.rng());
}

Policy::ForecastShape PlanningPolicy::forecast_shape() const {
  return {exogenous_, static_cast<std::size_t>(config_.horizon)};
}

ActorSlot PlanningPolicy::make_actor_state() const { return std::make_unique<LastPlan>(); }

void PlanningPolicy::reset_actor_state(ActorState& state) const { last_plan_of(state).actions.clear(); }

Action PlanningPolicy::act_one(const ActContext& context, ActorSlot& slot) {
  if (!slot) slot = make_actor_state();
  const std::vector<float> obs = preprocess(context.obs);
  return decide(obs, context.ahead, context.explore, context.env_steps, context.steps_left, context.incumbent, *slot);
}

void PlanningPolicy::act_rows(const nn::ConstMatrixRef& obs, bool explore, std::int64_t env_steps,
                              std::span<ActorSlot> slots, std::vector<Action>& out) {
  LastPlan independent;  // a row without a stream of its own plans from scratch
  std::vector<float> row(static_cast<std::size_t>(obs.cols()));
  for (Eigen::Index r = 0; r < obs.rows(); ++r) {
    for (Eigen::Index c = 0; c < obs.cols(); ++c) row[static_cast<std::size_t>(c)] = obs(r, c);
    independent.actions.clear();
    ActorState& state = slots.empty() ? independent : *slots[static_cast<std::size_t>(r)];
    out.push_back(decide(row, {}, explore, env_steps, 0, nullptr, state));
  }
}

Action PlanningPolicy::uniform_action() {
  Action a;
  if (space_.has_discrete()) a.discrete = std::uniform_int_distribution<int>(0, space_.n - 1)(rng_);
  for (int j = 0; j < space_.continuous_dim(); ++j) {
    a.continuous.push_back(std::uniform_real_distribution<float>(space_.low[j], space_.high[j])(rng_));
  }
  return a;
}

void PlanningPolicy::add_incumbent_candidates(const Action& incumbent, const std::vector<Action>& last_plan,
                                              int horizon, std::vector<std::vector<Action>>& candidates) const {
  if (space_.has_discrete() ? incumbent.discrete < 0 || incumbent.discrete >= space_.n : incumbent.discrete >= 0) {
    throw std::invalid_argument("the incumbent's discrete action " + std::to_string(incumbent.discrete) +
                                " is not one of this action space's");
  }
  if (static_cast<int>(incumbent.continuous.size()) != space_.continuous_dim()) {
    throw std::invalid_argument("the incumbent's action has " + std::to_string(incumbent.continuous.size()) +
                                " continuous values, expected " + std::to_string(space_.continuous_dim()));
  }
  Action now = incumbent;
  for (int j = 0; j < space_.continuous_dim(); ++j) now.continuous[j] = std::clamp(now.continuous[j], space_.low[j], space_.high[j]);
  // Its action held; and its action now, then the last plan from the step after this one
  // (as many as the samples leave room for: they are among them).
  const auto steps = static_cast<std::size_t>(horizon);
  const auto room = static_cast<std::size_t>(config_.samples);
  if (candidates.size() < room) candidates.emplace_back(steps, now);
  if (last_plan.size() > 2 && candidates.size() < room) {
    std::vector<Action> then_plan = {now};
    then_plan.insert(then_plan.end(), last_plan.begin() + 2, last_plan.end());
    then_plan.resize(steps, then_plan.back());
    candidates.push_back(std::move(then_plan));
  }
}

Action PlanningPolicy::decide(std::span<const float> obs, std::span<const double> ahead, bool explore,
                              std::int64_t env_steps, std::int64_t steps_left, const Action* incumbent,
                              ActorState& state) {
  LastPlan& last = last_plan_of(state);
  if (explore && (env_steps < config_.learning_starts ||
                  std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < config_.explore_probability)) {
    last.actions.clear();  // the plan no longer describes what the stream does
    return uniform_action();
  }
  // No further than the episode's end: what comes after it is not the plant's to earn.
  const int horizon = plan_steps(config_.horizon, steps_left);
  const std::size_t width = exogenous_.size();
  const std::size_t needed = width * static_cast<std::size_t>(horizon - 1);
  if (!ahead.empty() && (width == 0 || ahead.size() % width != 0 || ahead.size() < needed)) {
    throw std::invalid_argument("a forecast of " + std::to_string(ahead.size()) + " values is not " +
                                std::to_string(horizon - 1) + " or more rows of " + std::to_string(width) +
                                " exogenous values");
  }
  PlanRequest request;
  request.obs = obs;
  request.horizon = horizon;
  request.exogenous = exogenous_;
  // The forecast's rows; without one, the present values held.
  std::vector<std::vector<float>> forecast;
  if (width > 0) {
    std::vector<float> held;
    for (int c : exogenous_) held.push_back(obs[static_cast<std::size_t>(c)]);
    for (int k = 0; k + 1 < horizon; ++k) {
      if ((static_cast<std::size_t>(k) + 1) * width <= ahead.size()) {
        for (std::size_t c = 0; c < width; ++c) held[c] = static_cast<float>(ahead[k * width + c]);
      }
      forecast.push_back(held);
    }
  }
  request.forecast = forecast;
  if (!bands_.empty()) {
    const double scale = input_scaler() != nullptr ? input_scaler()->scale_reward(1.0) : 1.0;
    request.known_reward = [this, scale](const Eigen::MatrixXd& start, const Eigen::MatrixXd& next,
                                         Eigen::VectorXd& reward) {
      for (Eigen::Index i = 0; i < next.rows(); ++i) {
        reward(i) += scale * comfort_reward(bands_, [&](int c) { return start(i, c); }, [&](int c) { return next(i, c); });
      }
    };
  }
  if (last.actions.size() > 1) {
    std::vector<Action> shifted(last.actions.begin() + 1, last.actions.end());
    shifted.resize(static_cast<std::size_t>(horizon), shifted.back());
    request.candidates.push_back(std::move(shifted));
  }
  if (incumbent != nullptr) add_incumbent_candidates(*incumbent, last.actions, horizon, request.candidates);
  Plan plan = planner_.plan(model_, request);
  last.actions = std::move(plan.actions);
  return last.actions.front();
}

}  // namespace tcrl::agents
