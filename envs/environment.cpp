#include "envs/environment.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "envs/cartpole.h"
#include "envs/pendulum.h"

namespace tcrl::envs {
namespace {

template <class Array>
std::vector<double> to_vector(const Array& a) {
  return {a.begin(), a.end()};
}

template <class State>
State to_state(const std::vector<double>& values, const std::string& env) {
  State state{};
  if (values.size() != state.size()) {
    throw std::invalid_argument(env + " initial_state has " + std::to_string(values.size()) +
                                " values, expected " + std::to_string(state.size()));
  }
  std::copy(values.begin(), values.end(), state.begin());
  return state;
}

class CartPoleEnvironment final : public Environment {
 public:
  const EnvSpec& spec() const override {
    static const EnvSpec spec{"cartpole", CartPole::kObsDim, CartPole::kNumActions, {}, {},
                              CartPole::kMaxEpisodeSteps, CartPole::kObsDim};
    return spec;
  }
  std::vector<double> reset(std::optional<std::uint64_t> seed) override {
    return to_vector(env_.reset(seed));
  }
  std::vector<double> set_state(const std::vector<double>& state) override {
    env_.set_state(to_state<CartPole::State>(state, "cartpole"));
    return to_vector(env_.state());
  }
  EnvStep step(const EnvAction& action) override {
    if (!action.continuous.empty()) {
      throw std::invalid_argument("cartpole takes a discrete action 0 or 1, got a vector");
    }
    const auto r = env_.step(action.discrete);
    return {to_vector(r.obs), r.reward, r.terminated, r.truncated};
  }
  std::vector<double> state() const override { return to_vector(env_.state()); }
  int elapsed_steps() const override { return env_.elapsed_steps(); }

 private:
  CartPole env_;
};

class PendulumEnvironment final : public Environment {
 public:
  const EnvSpec& spec() const override {
    static const EnvSpec spec{"pendulum", Pendulum::kObsDim, 0, {-Pendulum::kMaxTorque},
                              {Pendulum::kMaxTorque}, Pendulum::kMaxEpisodeSteps, 2};
    return spec;
  }
  std::vector<double> reset(std::optional<std::uint64_t> seed) override {
    return to_vector(env_.reset(seed));
  }
  std::vector<double> set_state(const std::vector<double>& state) override {
    env_.set_state(to_state<Pendulum::State>(state, "pendulum"));
    return to_vector(env_.observation());
  }
  EnvStep step(const EnvAction& action) override {
    if (action.continuous.size() != 1) {
      throw std::invalid_argument("pendulum takes one torque value, got " +
                                  std::to_string(action.continuous.size()));
    }
    const auto r = env_.step(action.continuous[0]);
    return {to_vector(r.obs), r.reward, r.terminated, r.truncated};
  }
  std::vector<double> state() const override { return to_vector(env_.state()); }
  int elapsed_steps() const override { return env_.elapsed_steps(); }

 private:
  Pendulum env_;
};

// What the building plants (the cooling plant, the heat-pump office) share as
// environments: a day per episode, a plant in double precision, and the day's energy,
// cost and comfort violation as the episode's totals. Each plant's variants say how an
// EnvAction becomes a plant action (plant_action) and back (of_plant_action).
template <class Plant>
class BuildingEnvironment : public Environment {
 public:
  std::vector<double> reset(std::optional<std::uint64_t> seed) override {
    totals_ = {};
    return to_vector(plant_.reset(seed));
  }
  std::vector<double> set_state(const std::vector<double>& state) override {
    totals_ = {};
    plant_.set_state(to_state<typename Plant::State>(state, spec().name));
    return to_vector(plant_.observation());
  }
  EnvStep step(const EnvAction& action) override {
    const auto r = plant_.step(plant_action(action));
    totals_.energy_kwh += plant_.last_cost().energy_kwh;
    totals_.cost += plant_.last_cost().cost;
    totals_.violation_kh += plant_.last_cost().violation_kh;
    return {to_vector(r.obs), r.reward, r.terminated, r.truncated};
  }
  std::vector<double> state() const override { return to_vector(plant_.state()); }
  // The plant's expected observations after the current one, their exogenous components.
  std::vector<double> forecast() const override {
    const std::vector<typename Plant::Obs> ahead = plant_.expected_observations();
    std::vector<double> rows;
    for (std::size_t k = 1; k < ahead.size(); ++k) {
      for (int c : Plant::kExogenous) rows.push_back(ahead[k][c]);
    }
    return rows;
  }
  int elapsed_steps() const override { return plant_.elapsed_steps(); }
  std::vector<std::pair<std::string, double>> episode_totals() const override {
    return {{"energy_kwh", totals_.energy_kwh}, {"cost", totals_.cost}, {"violation_kh", totals_.violation_kh}};
  }

 protected:
  // Throws std::invalid_argument on an action of the wrong kind or size for the variant.
  virtual typename Plant::Action plant_action(const EnvAction& action) const = 0;
  const Plant& plant() const { return plant_; }

 private:
  Plant plant_;
  typename Plant::StepCost totals_;
};

// The cooling plant (envs/COOLING.md) in three variants: a set-point and two valves
// (hybrid), the set-point alone with the valves fixed at 60 % open, or the valves
// alone with the set-point fixed at its middle (10 °C).
class CoolingEnvironment final : public BuildingEnvironment<CoolingPlant> {
 public:
  enum class Variant { hybrid, setpoint, valves };
  explicit CoolingEnvironment(Variant variant) : variant_(variant) {}

  const EnvSpec& spec() const override {
    const std::vector<int> exogenous(CoolingPlant::kExogenous.begin(), CoolingPlant::kExogenous.end());
    static const EnvSpec hybrid{"cooling", CoolingPlant::kObsDim, CoolingPlant::kSetpoints, {-1.0, -1.0}, {1.0, 1.0},
                                CoolingPlant::kMaxEpisodeSteps, CoolingPlant::kStateDim, exogenous};
    static const EnvSpec setpoint{"cooling-setpoint", CoolingPlant::kObsDim, CoolingPlant::kSetpoints, {}, {},
                                  CoolingPlant::kMaxEpisodeSteps, CoolingPlant::kStateDim, exogenous};
    static const EnvSpec valves{"cooling-valves", CoolingPlant::kObsDim, 0, {-1.0, -1.0}, {1.0, 1.0},
                                CoolingPlant::kMaxEpisodeSteps, CoolingPlant::kStateDim, exogenous};
    return variant_ == Variant::hybrid ? hybrid : variant_ == Variant::setpoint ? setpoint : valves;
  }
  EnvAction baseline_action(const std::vector<double>& obs) const override {
    return variant_action(spec().name, cooling_baseline(obs));
  }

 private:
  static constexpr double kFixedValve = 0.2;  // 60 % open
  static constexpr int kFixedSetpoint = 2;    // 10 °C

  CoolingPlant::Action plant_action(const EnvAction& action) const override {
    CoolingPlant::Action a;
    a.setpoint = kFixedSetpoint;
    a.valve.fill(kFixedValve);
    const bool wants_discrete = variant_ != Variant::valves, wants_box = variant_ != Variant::setpoint;
    if (wants_discrete) {
      if (action.discrete < 0 || action.discrete >= CoolingPlant::kSetpoints) {
        throw std::invalid_argument(spec().name + " takes a set-point index 0 to 4, got " +
                                    std::to_string(action.discrete));
      }
      a.setpoint = action.discrete;
    }
    if (wants_box != (action.continuous.size() == CoolingPlant::kSites)) {
      throw std::invalid_argument(spec().name + (wants_box ? " takes two valve settings, got " : " takes no valve "
                                                                                                 "settings, got ") +
                                  std::to_string(action.continuous.size()));
    }
    if (wants_box) std::copy(action.continuous.begin(), action.continuous.end(), a.valve.begin());
    return a;
  }

  Variant variant_;
};

// The heat-pump office (envs/HEATING.md) in three variants: a compressor stage and the
// slab/fan-coil split (hybrid), the stage alone with the split fixed at half, or a
// modulating compressor (a continuous level) with the split fixed at half.
class HeatingEnvironment final : public BuildingEnvironment<HeatingPlant> {
 public:
  enum class Variant { hybrid, stage, modulating };
  explicit HeatingEnvironment(Variant variant) : variant_(variant) {}

  const EnvSpec& spec() const override {
    const std::vector<int> exogenous(HeatingPlant::kExogenous.begin(), HeatingPlant::kExogenous.end());
    static const EnvSpec hybrid{"heating", HeatingPlant::kObsDim, HeatingPlant::kStages, {-1.0}, {1.0},
                                HeatingPlant::kMaxEpisodeSteps, HeatingPlant::kStateDim, exogenous};
    static const EnvSpec stage{"heating-stage", HeatingPlant::kObsDim, HeatingPlant::kStages, {}, {},
                               HeatingPlant::kMaxEpisodeSteps, HeatingPlant::kStateDim, exogenous};
    static const EnvSpec modulating{"heating-modulating", HeatingPlant::kObsDim, 0, {-1.0}, {1.0},
                                    HeatingPlant::kMaxEpisodeSteps, HeatingPlant::kStateDim, exogenous};
    return variant_ == Variant::hybrid ? hybrid : variant_ == Variant::stage ? stage : modulating;
  }
  EnvAction baseline_action(const std::vector<double>& obs) const override {
    return variant_action(spec().name, heating_baseline(obs));
  }

 private:
  static constexpr double kFixedSplit = 0.0;  // half the heat to the slab

  HeatingPlant::Action plant_action(const EnvAction& action) const override {
    const bool wants_discrete = variant_ != Variant::modulating, wants_box = variant_ != Variant::stage;
    if (wants_discrete && (action.discrete < 0 || action.discrete >= HeatingPlant::kStages)) {
      throw std::invalid_argument(spec().name + " takes a compressor stage 0 to 3, got " +
                                  std::to_string(action.discrete));
    }
    if (wants_box != (action.continuous.size() == 1)) {
      throw std::invalid_argument(spec().name + (wants_box ? " takes one continuous value, got " : " takes no "
                                                                                                  "continuous values, got ") +
                                  std::to_string(action.continuous.size()));
    }
    HeatingPlant::Action a{0.0, kFixedSplit};
    switch (variant_) {
      case Variant::hybrid:
        a = {static_cast<double>(action.discrete), action.continuous[0]};
        break;
      case Variant::stage:
        a.level = action.discrete;
        break;
      case Variant::modulating:
        a.level = (std::clamp(action.continuous[0], -1.0, 1.0) + 1.0) * HeatingPlant::kMaxLevel / 2.0;
        break;
    }
    return a;
  }

  Variant variant_;
};

}  // namespace

EnvAction variant_action(const std::string& env, const CoolingPlant::Action& a) {
  if (env == "cooling") return {a.setpoint, {a.valve.begin(), a.valve.end()}};
  if (env == "cooling-setpoint") return {a.setpoint, {}};
  if (env == "cooling-valves") return {-1, {a.valve.begin(), a.valve.end()}};
  throw std::invalid_argument(env + " is not a variant of the cooling plant");
}

EnvAction variant_action(const std::string& env, const HeatingPlant::Action& a) {
  const int stage = static_cast<int>(std::lround(a.level));
  if (env == "heating") return {stage, {a.split}};
  if (env == "heating-stage") return {stage, {}};
  if (env == "heating-modulating") return {-1, {a.level / (HeatingPlant::kMaxLevel / 2.0) - 1.0}};
  throw std::invalid_argument(env + " is not a variant of the heating plant");
}

EnvAction Environment::baseline_action(const std::vector<double>&) const {
  throw std::logic_error(spec().name + " has no baseline controller");
}

const std::vector<std::string>& environment_names() {
  static const std::vector<std::string> names = {"cartpole",         "pendulum", "cooling",       "cooling-setpoint",
                                                 "cooling-valves",   "heating",  "heating-stage", "heating-modulating"};
  return names;
}

std::unique_ptr<Environment> make_environment(const std::string& name) {
  if (name == "cartpole") return std::make_unique<CartPoleEnvironment>();
  if (name == "pendulum") return std::make_unique<PendulumEnvironment>();
  if (name == "cooling") return std::make_unique<CoolingEnvironment>(CoolingEnvironment::Variant::hybrid);
  if (name == "cooling-setpoint") return std::make_unique<CoolingEnvironment>(CoolingEnvironment::Variant::setpoint);
  if (name == "cooling-valves") return std::make_unique<CoolingEnvironment>(CoolingEnvironment::Variant::valves);
  if (name == "heating") return std::make_unique<HeatingEnvironment>(HeatingEnvironment::Variant::hybrid);
  if (name == "heating-stage") return std::make_unique<HeatingEnvironment>(HeatingEnvironment::Variant::stage);
  if (name == "heating-modulating") return std::make_unique<HeatingEnvironment>(HeatingEnvironment::Variant::modulating);
  std::string names;
  for (const auto& n : environment_names()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown environment \"" + name + "\": expected one of " + names);
}

}  // namespace tcrl::envs
