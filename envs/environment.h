// The bundled environments behind one run-time interface, for tools and run loops
// that pick an environment by name. No I/O.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "envs/cooling.h"
#include "envs/heating.h"

namespace tcrl::envs {

// A run with seed s is evaluated on the episodes that follow reset(s + kEvalSeedOffset):
// evaluation starts are drawn from a stream apart from training's, and every controller of
// a seed (learned, rule or oracle) is evaluated on the same ones.
constexpr std::uint64_t kEvalSeedOffset = 1'000'003;
// tcrl-train --keep-best validates on the episodes that follow reset(s + kValidationSeedOffset):
// the same ones at every validation, none of them an evaluation episode.
constexpr std::uint64_t kValidationSeedOffset = 2'000'029;

struct EnvSpec {
  std::string name;          // one of environment_names()
  int obs_dim = 0;
  int n_actions = 0;         // discrete actions; 0 for a box
  std::vector<double> low;   // box bounds; empty for discrete (both set: a hybrid action)
  std::vector<double> high;
  int max_episode_steps = 0;
  int state_dim = 0;         // length of an exact initial state for set_state()
  // The observation components no action drives (loads, prices, the hour), which
  // forecast() gives ahead; empty for an env without a forecast.
  std::vector<int> exogenous = {};
};

struct EnvAction {
  int discrete = -1;
  std::vector<double> continuous;
};

struct EnvStep {
  std::vector<double> obs;
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual const EnvSpec& spec() const = 0;
  // A new episode; a seed reseeds the generator, without one it continues.
  virtual std::vector<double> reset(std::optional<std::uint64_t> seed = std::nullopt) = 0;
  // A new episode from exactly this state (spec().state_dim values); returns the observation.
  // Throws std::invalid_argument on a wrong size.
  virtual std::vector<double> set_state(const std::vector<double>& state) = 0;
  // Throws std::invalid_argument on an action of the wrong kind or size.
  virtual EnvStep step(const EnvAction& action) = 0;
  // The internal state after the last reset or step.
  virtual std::vector<double> state() const = 0;
  virtual int elapsed_steps() const = 0;
  // Totals since the last reset that the env reports beside its return (the cooling
  // plant's energy, cost and comfort violation); none for the others.
  virtual std::vector<std::pair<std::string, double>> episode_totals() const { return {}; }
  // What a forecast says spec().exogenous will be from the next step to the episode's end,
  // row after row (row k: k + 1 steps ahead); empty for an env without one.
  virtual std::vector<double> forecast() const { return {}; }
  // A documented rule-based controller's action for obs, for envs that have one (the
  // cooling plant's); throws std::logic_error for the others.
  virtual EnvAction baseline_action(const std::vector<double>& obs) const;
};

// A whole-plant action of a building plant in the terms of one of its env variants, the
// variant's fixed part dropped: how a controller written for the whole plant (its simple
// baseline, a tuned rule) drives a variant. Throws std::invalid_argument for an env that
// is not a variant of that plant.
EnvAction variant_action(const std::string& env, const CoolingPlant::Action& action);
EnvAction variant_action(const std::string& env, const HeatingPlant::Action& action);

// The names make_environment accepts.
const std::vector<std::string>& environment_names();

// Throws std::invalid_argument for an unknown name.
std::unique_ptr<Environment> make_environment(const std::string& name);

}  // namespace tcrl::envs
