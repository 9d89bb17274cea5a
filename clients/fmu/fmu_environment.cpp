#include "clients/fmu/fmu_environment.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tcrl::fmu {
namespace {

// The place of v in list, added at the end when it is not there yet.
std::size_t slot_of(std::vector<const ScalarVariable*>& list, const ScalarVariable* v) {
  const auto at = std::find(list.begin(), list.end(), v);
  if (at != list.end()) return static_cast<std::size_t>(at - list.begin());
  list.push_back(v);
  return list.size() - 1;
}

constexpr std::uint64_t kMaxFmiInteger = 2147483647;  // an episode seed is an fmi2Integer
// The most rows a forecast gives: no plan looks further ahead (mpc's horizon is at most
// 1000 steps), and a year-long episode's forecast to its end would cost a year of rows a step.
constexpr int kMaxForecastRows = 1000;

}  // namespace

FmuEnvironment::FmuEnvironment(std::shared_ptr<FmuPackage> package, std::shared_ptr<const FmuMap> map,
                               std::string name, FmuLogSink sink, LatestReset latest)
    : package_(std::move(package)),
      map_(std::move(map)),
      reward_(map_->reward.text(), map_->where + ": reward", package_->description()),
      sink_(std::move(sink)),
      latest_(std::move(latest)) {
  if (map_->terminate) terminate_.emplace(map_->terminate->text(), map_->where + ": terminate", package_->description());
  spec_.name = std::move(name);
  spec_.obs_dim = static_cast<int>(map_->observation.size());
  spec_.n_actions = map_->discrete ? static_cast<int>(map_->discrete->values.size()) : 0;
  for (const auto& input : map_->continuous) {
    spec_.low.push_back(input.low);
    spec_.high.push_back(input.high);
  }
  spec_.max_episode_steps = map_->episode_steps;
  spec_.state_dim = 0;
  forecast_of_ = exogenous_observations(*map_);
  for (const auto& b : forecast_of_) spec_.exogenous.push_back(b.observation);
  for (const auto& o : map_->observation) read_.push_back(o.variable);
  for (const auto* v : reward_.variables()) reward_at_.push_back(slot_of(read_, v));
  if (terminate_) {
    for (const auto* v : terminate_->variables()) terminate_at_.push_back(slot_of(read_, v));
  }
  for (const auto* v : map_->summed) summed_at_.push_back(slot_of(read_, v));
  if (map_->incumbent) {
    const std::string where = map_->where + ": incumbent";
    if (map_->incumbent->discrete) incumbent_discrete_.emplace(map_->incumbent->discrete->text(), where, package_->description());
    for (const auto& f : map_->incumbent->continuous) incumbent_continuous_.emplace_back(f.text(), where, package_->description());
    auto slots = [&](const SignalExpression& f) {
      std::vector<std::size_t> at;
      for (const auto* v : f.variables()) at.push_back(slot_of(read_, v));
      return at;
    };
    if (incumbent_discrete_) incumbent_at_.push_back(slots(*incumbent_discrete_));
    for (const auto& f : incumbent_continuous_) incumbent_at_.push_back(slots(f));
  }
  reward_values_.resize(reward_at_.size());
  terminate_values_.resize(terminate_at_.size());
  totals_.assign(map_->summed.size(), 0.0);
}

FmuEnvironment::~FmuEnvironment() {
  if (latest_ && *latest_ == this) *latest_ = nullptr;
}

void FmuEnvironment::start_instance() {
  // Every episode starts the same (no value drawn per episode): an FMU that can keep its
  // state goes back to the one after its first initialisation, which can cost far more
  // than a step (a Modelica model's initial equations, an EnergyPlus warm-up).
  const bool drawn_start = map_->boundary && map_->boundary->drawn_start;
  const bool same_start = !drawn_start && std::none_of(map_->start_values.begin(), map_->start_values.end(),
                                                       [](const StartValue& v) { return v.kind != StartValue::Kind::fixed; });
  double episode_start = map_->start_time;
  if (drawn_start) {
    const int episode = std::uniform_int_distribution<int>(0, map_->boundary->episodes_covered - 1)(rng_);
    episode_start += static_cast<double>(episode) * map_->step * map_->episode_steps;
  }
  if (instance_ && !broken_ && same_start && instance_->has_kept_state()) {
    try {
      instance_->restore_kept_state();
      time_ = episode_start;
      set_boundary();
      return;
    } catch (const FmuCallError&) {
      instance_.reset();  // a state it cannot go back to: a new instance
    }
  }
  if (instance_ && !broken_) {
    try {
      instance_->reset();
    } catch (const FmuCallError&) {
      instance_.reset();  // an FMU that cannot reset gets a new instance
    }
  } else {
    instance_.reset();
  }
  if (!instance_) instance_ = package_->instantiate(sink_);
  broken_ = false;
  for (const StartValue& start : map_->start_values) {
    double value = start.value;
    if (start.kind == StartValue::Kind::uniform) {
      value = start.low + (start.high - start.low) * std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
    } else if (start.kind == StartValue::Kind::episode_seed) {
      value = static_cast<double>(episode_seed_);
    }
    instance_->set(*start.variable, value);
  }
  time_ = episode_start;
  instance_->setup_experiment(time_, time_ + map_->step * map_->episode_steps);
  instance_->enter_initialization_mode();
  set_boundary();
  instance_->exit_initialization_mode();
  if (same_start && package_->description().can_get_and_set_state) instance_->keep_state();
}

void FmuEnvironment::set_boundary() {
  if (!map_->boundary) return;
  const InputSeries& series = map_->boundary->series;
  for (std::size_t k = 0; k < series.variables.size(); ++k) instance_->set(*series.variables[k], series.value(k, time_));
}

std::vector<double> FmuEnvironment::forecast() const {
  std::vector<double> rows;
  if (forecast_of_.empty() || !instance_) return rows;
  // A random walk over the lead time, drawn afresh each step (the same draws within one):
  // its standard deviation a day ahead is the map's error.
  constexpr double kDay = 86400.0;
  std::seed_seq seeds{episode_seed_, static_cast<std::uint64_t>(steps_), static_cast<std::uint64_t>(time_)};
  std::mt19937_64 draws(seeds);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double per_step = std::sqrt(map_->step / kDay);
  std::vector<double> error(forecast_of_.size(), 0.0);
  for (int k = 1; steps_ + k <= map_->episode_steps && k <= kMaxForecastRows; ++k) {
    const double t = time_ + k * map_->step;
    for (std::size_t i = 0; i < forecast_of_.size(); ++i) {
      const std::optional<std::size_t> column = forecast_of_[i].column;
      if (!column) {  // a signal the FMU makes: held
        rows.push_back(obs_[static_cast<std::size_t>(forecast_of_[i].observation)]);
        continue;
      }
      const double sigma = map_->boundary->forecast_error[*column];
      if (sigma > 0) error[i] += sigma * per_step * normal(draws);
      rows.push_back(map_->boundary->series.value(*column, t) + error[i]);
    }
  }
  return rows;
}

void FmuEnvironment::read_signals() {
  instance_->get(read_, values_);
  obs_.assign(values_.begin(), values_.begin() + spec_.obs_dim);
  if (map_->incumbent) evaluate_incumbent();
}

void FmuEnvironment::evaluate_incumbent() {
  std::vector<double> inputs;
  auto value = [&](SignalExpression& f, const std::vector<std::size_t>& at) {
    inputs.clear();
    for (std::size_t slot : at) inputs.push_back(values_[slot]);
    return f.evaluate(inputs);
  };
  std::size_t formula = 0;
  incumbent_ = {};
  if (incumbent_discrete_) {
    const double x = value(*incumbent_discrete_, incumbent_at_[formula++]);
    const std::vector<double>& choices = map_->discrete->values;
    std::size_t nearest = 0;
    for (std::size_t k = 1; k < choices.size(); ++k) {
      if (std::abs(choices[k] - x) < std::abs(choices[nearest] - x)) nearest = k;
    }
    incumbent_.discrete = static_cast<int>(nearest);
  }
  for (std::size_t i = 0; i < incumbent_continuous_.size(); ++i) {
    const double x = value(incumbent_continuous_[i], incumbent_at_[formula++]);
    incumbent_.continuous.push_back(std::clamp(x, map_->continuous[i].low, map_->continuous[i].high));
  }
}

envs::EnvAction FmuEnvironment::incumbent_action() const {
  if (!map_->incumbent) {
    throw std::invalid_argument(map_->where + " has no [incumbent] section: give the plant's controller as formulas "
                                "(docs/FMU.md) for --baseline, --shadow and a guard rail's fallback");
  }
  return incumbent_;
}

std::vector<double> FmuEnvironment::reset(std::optional<std::uint64_t> seed) {
  if (seed) {
    rng_.seed(*seed);
    episode_seed_ = *seed % kMaxFmiInteger;
  } else {
    episode_seed_ = rng_() % kMaxFmiInteger;
  }
  if (latest_) *latest_ = this;
  start_instance();
  steps_ = 0;
  std::fill(totals_.begin(), totals_.end(), 0.0);
  read_signals();
  return obs_;
}

std::vector<double> FmuEnvironment::set_state(const std::vector<double>&) {
  throw std::invalid_argument(spec_.name + ": an FMU keeps its own state; set its start values in the map's [parameters]");
}

envs::EnvStep FmuEnvironment::step(const envs::EnvAction& action) {
  if (!instance_) throw std::logic_error(spec_.name + ": step before reset");
  if (broken_) throw std::logic_error(spec_.name + ": step after a failed step; reset first");
  const FmuMap& m = *map_;
  if (m.discrete && (action.discrete < 0 || action.discrete >= spec_.n_actions)) {
    throw std::invalid_argument(spec_.name + " takes a discrete action 0 to " + std::to_string(spec_.n_actions - 1) +
                                ", got " + std::to_string(action.discrete));
  }
  if (action.continuous.size() != m.continuous.size()) {
    throw std::invalid_argument(spec_.name + " takes " + std::to_string(m.continuous.size()) +
                                " continuous action values, got " + std::to_string(action.continuous.size()));
  }
  try {
    if (m.discrete) instance_->set(*m.discrete->variable, m.discrete->values[static_cast<std::size_t>(action.discrete)]);
    for (std::size_t i = 0; i < m.continuous.size(); ++i) {
      const double value = action.continuous[i];
      if (!std::isfinite(value)) throw std::invalid_argument(spec_.name + ": continuous action value is not finite");
      instance_->set(*m.continuous[i].variable, std::clamp(value, m.continuous[i].low, m.continuous[i].high));
    }
    const fmi2Status status = instance_->do_step(time_, m.step);
    const bool model_ended = status == fmi2Discard && instance_->model_terminated();
    if (status == fmi2OK || status == fmi2Warning || model_ended) {
      time_ += m.step;
      if (!model_ended) set_boundary();  // before the step counts: a refused input fails the step below
      ++steps_;
      read_signals();
      for (std::size_t i = 0; i < reward_at_.size(); ++i) reward_values_[i] = values_[reward_at_[i]];
      envs::EnvStep result{obs_, reward_.evaluate(reward_values_), false, false};
      if (terminate_) {
        for (std::size_t i = 0; i < terminate_at_.size(); ++i) terminate_values_[i] = values_[terminate_at_[i]];
        result.terminated = terminate_->evaluate(terminate_values_) != 0.0;
      }
      if (model_ended) {  // the model ended its simulation: the episode ends there, and a new instance starts the next
        result.terminated = true;
        broken_ = true;
      }
      for (std::size_t i = 0; i < summed_at_.size(); ++i) totals_[i] += values_[summed_at_[i]];
      result.truncated = !result.terminated && steps_ >= m.episode_steps;
      return result;
    }
    if (sink_) {
      sink_(status, "tcrl-fmu", "fmi2DoStep at t = " + std::to_string(time_) + " returned " + status_name(status) +
                                    ": the episode ends truncated and the next starts on a new instance");
    }
  } catch (const FmuCallError& e) {
    if (sink_) sink_(fmi2Error, "tcrl-fmu", std::string(e.what()) + ": the episode ends truncated");
  }
  ++faults_;
  broken_ = true;
  ++steps_;
  return {obs_, 0.0, false, true};
}

std::vector<std::pair<std::string, double>> FmuEnvironment::episode_totals() const {
  std::vector<std::pair<std::string, double>> totals;
  for (std::size_t i = 0; i < map_->summed.size(); ++i) totals.emplace_back(map_->summed[i]->name, totals_[i]);
  return totals;
}

}  // namespace tcrl::fmu
