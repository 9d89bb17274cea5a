// Raw plant signals in, float32 core inputs out. A session scales every observation the
// same way for acting and for learning, in double precision, so it can take values of the
// size plants send (watts, pascals: 1e7 and beyond) that the float32 core could not:
// a mean and variance per signal gathered over the warm-up (the env steps before learning
// starts) and then held, or declared ranges mapped to [-1, 1]; then a clip. Rewards are
// multiplied by reward_scale, and divided by the warm-up's root mean square with
// reward_scaling warmup (or auto, when a warm-up reward is far from order 1). obs_scaling
// auto decides at the end of the warm-up: running when any observation was far from order
// 1, else none.
// agents/scaled_feed.h holds the warm-up's transitions until the statistics hold;
// docs/ALGORITHMS.md documents the formulas.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agents/config.h"
#include "agents/state_formats.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// "auto", "none", "running" or "range": the names obs_scaling takes.
const char* obs_scaling_name(ObsScaling scaling);
// "auto", "fixed" or "warmup": the names reward_scaling takes.
const char* reward_scaling_name(RewardScaling scaling);

// The warm-up is the env steps before learning starts, at most this many: enough for the
// statistics, and what a session holds stays bounded.
constexpr std::int64_t kMaxWarmupSteps = 10000;

class InputScaler {
 public:
  // warmup_steps: the agent's learning_starts; the warm-up lasts that many env steps, at
  // most kMaxWarmupSteps, when there is anything to gather or decide. Throws
  // ConfigError (field obs_low) when the declared ranges do not have obs_dim values.
  InputScaler(const InputConfig& config, int obs_dim, std::int64_t warmup_steps = 0);

  // The largest raw magnitude an observation may have: the core's own limit when nothing is
  // scaled, else 1e30 (the statistics are computed in double).
  double max_raw_obs() const;
  // Counts raw (obs_dim values) into the statistics until they hold, and notes during the
  // warm-up whether any signal is far from order 1.
  void observe(std::span<const double> raw);
  // A reward of the warm-up, for reward_scaling auto and warmup.
  void observe_reward(double raw);
  // Ends the warm-up: auto scaling is decided, the statistics and the reward factor hold.
  // Returns what was decided for the user to know (once), or nothing.
  std::optional<std::string> end_warmup();
  bool warming_up() const { return !warmup_done_; }
  std::int64_t warmup_steps() const { return warmup_steps_; }

  // The scaled, clipped observation the nets see.
  std::vector<float> scale(std::span<const double> raw) const;
  void scale_into(std::span<const double> raw, std::span<float> out) const;
  double scale_reward(double reward) const { return reward * reward_factor(); }
  // reward_scale times the warm-up's factor (1 until reward_scaling warmup or auto sets it).
  double reward_factor() const { return static_cast<double>(config_.reward_scale) * auto_reward_factor_; }

  const InputConfig& config() const { return config_; }
  // How observations are scaled now: auto reads as none or running.
  ObsScaling mode() const;
  // Running scaling: the statistics so far (std is 1 before two observations).
  std::int64_t count() const { return count_; }
  bool frozen() const;
  std::vector<double> mean() const { return mean_; }
  std::vector<double> std() const;

  // After the warm-up, on sessions whose observations are not scaled (or whose scaled
  // rewards are): a message naming the first signal far from order 1 the first time one
  // is seen, none afterwards.
  std::optional<std::string> check_unscaled(std::span<const double> obs, double reward);

  void save_state(nn::StateWriter& out) const;
  // Throws std::runtime_error when the state has another size or is impossible. Formats
  // before kFormatScalingWarmup had no warm-up: it counts as done, with no reward factor.
  void load_state(nn::StateReader& in);

 private:
  double scaled(std::size_t i, double x) const;
  double spread(std::size_t i) const;  // the running std of signal i, 1 before two observations
  bool counts_statistics() const;

  InputConfig config_;
  std::int64_t warmup_steps_;
  std::int64_t count_ = 0;
  std::vector<double> mean_, m2_;  // Welford's running mean and sum of squared deviations
  bool warmup_done_;
  bool auto_running_ = false;      // obs_scaling auto decided (or, in the warm-up, leans) running
  int large_obs_index_ = -1;       // the warm-up's largest signal beyond order 1, and its value
  double large_obs_value_ = 0.0;
  std::int64_t reward_count_ = 0;  // the warm-up's rewards: how many, the sum of squares, the largest
  double reward_sum_sq_ = 0.0;
  double large_reward_ = 0.0;
  double auto_reward_factor_ = 1.0;
  bool warned_ = false;
};

}  // namespace tcrl::agents
