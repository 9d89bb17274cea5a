// Raw plant signals in, float32 core inputs out. A session scales every observation the
// same way for acting and for learning, in double precision, so it can take values of the
// size plants send (watts, pascals: 1e7 and beyond) that the float32 core could not:
// running mean and variance per signal (frozen after obs_freeze_after observations when
// set), or declared ranges mapped to [-1, 1]; then a clip. Rewards are multiplied by
// reward_scale. docs/ALGORITHMS.md documents the formulas.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agents/config.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// "none", "running" or "range": the names obs_scaling takes.
const char* obs_scaling_name(ObsScaling scaling);

class InputScaler {
 public:
  // Throws ConfigError (field obs_low) when the declared ranges do not have obs_dim values.
  InputScaler(const InputConfig& config, int obs_dim);

  // The largest raw magnitude an observation may have: the core's own limit when nothing is
  // scaled, else 1e30 (the statistics are computed in double).
  double max_raw_obs() const;
  // Running scaling: counts raw (obs_dim values) into the mean and variance unless frozen.
  void observe(std::span<const double> raw);
  // The scaled, clipped observation the nets see.
  std::vector<float> scale(std::span<const double> raw) const;
  void scale_into(std::span<const double> raw, std::span<float> out) const;
  double scale_reward(double reward) const { return reward * config_.reward_scale; }

  const InputConfig& config() const { return config_; }
  // Running scaling: the statistics so far (std is 1 before two observations).
  std::int64_t count() const { return count_; }
  bool frozen() const;
  std::vector<double> mean() const { return mean_; }
  std::vector<double> std() const;

  // Unscaled sessions: a message naming the first signal (observation or reward) far from
  // order 1 the first time one is seen, none afterwards or when the inputs are scaled.
  std::optional<std::string> check_unscaled(std::span<const double> obs, double reward);

  void save_state(nn::StateWriter& out) const;
  // Throws std::runtime_error when the state has another size.
  void load_state(nn::StateReader& in);

 private:
  double scaled(std::size_t i, double x) const;
  double spread(std::size_t i) const;  // the running std of signal i, 1 before two observations

  InputConfig config_;
  std::int64_t count_ = 0;
  std::vector<double> mean_, m2_;  // Welford's running mean and sum of squared deviations
  bool warned_ = false;
};

}  // namespace tcrl::agents
