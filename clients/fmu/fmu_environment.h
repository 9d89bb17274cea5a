// An FMI 2.0 co-simulation FMU as an envs::Environment, through a map (fmu_map.h): reset
// makes or resets an instance, sets the episode's parameters and start values and
// initialises it (or, when every episode starts the same and the FMU can get and set its
// state, goes back to the state after its first initialisation); step sets the action's inputs, calls fmi2DoStep over one communication
// step and reads the observation, the reward formula and the end condition. A step the FMU
// answers with fmi2Discard or fmi2Error (or fmi2Fatal) ends the episode as truncated, with
// reward 0, and the next reset starts over on a new instance; faults() counts them. An
// fmi2Discard with fmi2Terminated is the model ending its own simulation: the episode ends
// terminated, with that step's observation and reward.
//
// A map's [boundary] inputs are set from its file at each episode's initialisation and
// after each step, to their values at the FMU's time then, so the observation shows the
// value the next step runs with; forecast() gives the observed ones from the next step to
// the episode's end, from the same file, with the map's forecast error (and [planner]'s
// exogenous signals held). With
// episode_start = "drawn" each episode starts a whole number of episodes into the file.
//
// Seeds: reset(s) gives the episode seed s itself (what a map's "episode-seed" parameter
// receives), so an FMU that seeds its own noise from it repeats tcrl-cooling's first
// episode of seed s; each later reset() draws the next episode's seed and uniform values
// from a generator seeded with s.
#pragma once

#include <cstdint>
#include <memory>
#include <random>

#include "clients/fmu/fmu_map.h"
#include "clients/fmu/fmu_package.h"
#include "envs/environment.h"

namespace tcrl::fmu {

class FmuEnvironment;
// Where the environment reset last is named, so an incumbent controller, which sees only
// the observation, can read the map's [incumbent] formulas from the FMU being run.
using LatestReset = std::shared_ptr<const FmuEnvironment*>;

class FmuEnvironment final : public envs::Environment {
 public:
  // name is the env's name in reports; sink receives the FMU's log messages; latest, when
  // given, is pointed at this env at each reset (and cleared when it goes).
  FmuEnvironment(std::shared_ptr<FmuPackage> package, std::shared_ptr<const FmuMap> map, std::string name,
                 FmuLogSink sink, LatestReset latest = nullptr);
  ~FmuEnvironment() override;

  const envs::EnvSpec& spec() const override { return spec_; }
  std::vector<double> reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  // An FMU's state is its own: throws std::invalid_argument.
  std::vector<double> set_state(const std::vector<double>& state) override;
  envs::EnvStep step(const envs::EnvAction& action) override;
  // The last observation (an FMU exposes no exact state).
  std::vector<double> state() const override { return obs_; }
  int elapsed_steps() const override { return steps_; }
  // The episode's sums of the map's [log] sum variables.
  std::vector<std::pair<std::string, double>> episode_totals() const override;
  // spec().exogenous from the next step to the episode's end, at most 1000 rows (the
  // longest plan): the boundary inputs from the file, [planner]'s exogenous ones held at
  // their present values; the same on every call within a step. Empty when the map names none.
  std::vector<double> forecast() const override;

  // Steps the FMU failed (fmi2Discard, fmi2Error, fmi2Fatal), since construction.
  int faults() const { return faults_; }
  // The FMU time at the current step (s).
  double time() const { return time_; }
  // The seed the current episode's instance received.
  std::uint64_t episode_seed() const { return episode_seed_; }
  // The map's incumbent controller's action for the FMU's state after the last reset or
  // step (its [incumbent] formulas). Throws std::invalid_argument when the map has none.
  envs::EnvAction incumbent_action() const;

 private:
  void start_instance();
  void read_signals();
  void evaluate_incumbent();
  void set_boundary();  // the boundary inputs at time_

  std::shared_ptr<FmuPackage> package_;
  std::shared_ptr<const FmuMap> map_;
  SignalExpression reward_;                    // this env's own copies of the map's formulas
  std::optional<SignalExpression> terminate_;
  std::optional<SignalExpression> incumbent_discrete_;
  std::vector<SignalExpression> incumbent_continuous_;
  std::vector<std::vector<std::size_t>> incumbent_at_;  // each incumbent formula's variables in read_
  envs::EnvAction incumbent_;
  FmuLogSink sink_;
  LatestReset latest_;
  envs::EnvSpec spec_;
  std::unique_ptr<FmuInstance> instance_;
  bool broken_ = false;  // the last step failed: the next episode makes a new instance
  std::vector<const ScalarVariable*> read_;  // observation, reward, end condition, sums: read each step
  std::vector<double> values_;
  std::vector<double> reward_values_, terminate_values_;
  std::vector<std::size_t> reward_at_, terminate_at_, summed_at_;
  std::vector<double> obs_;
  std::vector<double> totals_;
  std::mt19937_64 rng_{0};
  std::uint64_t episode_seed_ = 0;
  double time_ = 0;
  std::vector<ExogenousObservation> forecast_of_;  // spec_.exogenous
  int steps_ = 0;
  int faults_ = 0;
};

}  // namespace tcrl::fmu
