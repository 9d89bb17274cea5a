#include "agents/input_scaler.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "agents/settings.h"
#include "agents/signal_bounds.h"

namespace tcrl::agents {
namespace {

// Beyond these an observation or a (scaled) reward is far from order 1: the nets learn
// poorly from observations of tens (their first layer saturates) and Q values of rewards
// in the hundreds.
constexpr double kLargeObs = 10.0;
constexpr double kLargeReward = 100.0;

std::string short_number(double d) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", d);
  return text;
}

}  // namespace

const char* obs_scaling_name(ObsScaling scaling) {
  switch (scaling) {
    case ObsScaling::automatic:
      return "auto";
    case ObsScaling::running:
      return "running";
    case ObsScaling::range:
      return "range";
    case ObsScaling::none:
      break;
  }
  return "none";
}

const char* reward_scaling_name(RewardScaling scaling) {
  switch (scaling) {
    case RewardScaling::automatic:
      return "auto";
    case RewardScaling::warmup:
      return "warmup";
    case RewardScaling::fixed:
      break;
  }
  return "fixed";
}

InputScaler::InputScaler(const InputConfig& config, int obs_dim, std::int64_t warmup_steps)
    : config_(config),
      // Nothing to decide or gather: no warm-up.
      warmup_steps_(config.obs_scaling == ObsScaling::automatic || config.obs_scaling == ObsScaling::running ||
                            config.reward_scaling != RewardScaling::fixed
                        ? std::clamp<std::int64_t>(warmup_steps, 0, kMaxWarmupSteps)
                        : 0),
      mean_(static_cast<std::size_t>(obs_dim), 0.0),
      m2_(static_cast<std::size_t>(obs_dim), 0.0),
      warmup_done_(warmup_steps_ == 0) {
  if (config_.obs_scaling == ObsScaling::range && static_cast<int>(config_.obs_low.size()) != obs_dim) {
    throw ConfigError("obs_low", "obs_low and obs_high have " + std::to_string(config_.obs_low.size()) +
                                     " values, obs_dim is " + std::to_string(obs_dim));
  }
}

ObsScaling InputScaler::mode() const {
  if (config_.obs_scaling != ObsScaling::automatic) return config_.obs_scaling;
  return auto_running_ ? ObsScaling::running : ObsScaling::none;
}

double InputScaler::max_raw_obs() const {
  const bool may_scale = config_.obs_scaling != ObsScaling::none &&
                         !(config_.obs_scaling == ObsScaling::automatic && !warming_up() && !auto_running_);
  return may_scale ? kMaxRawSignal : kMaxCoreSignal;
}

bool InputScaler::frozen() const {
  if (config_.obs_freeze_after > 0) return count_ >= config_.obs_freeze_after;
  return warmup_steps_ > 0 && warmup_done_;  // with no warm-up (learning from the first step) they keep counting
}

bool InputScaler::counts_statistics() const {
  const bool running = config_.obs_scaling == ObsScaling::running ||
                       (config_.obs_scaling == ObsScaling::automatic && (warming_up() || auto_running_));
  return running && !frozen();
}

void InputScaler::observe(std::span<const double> raw) {
  if (warming_up()) {
    for (std::size_t i = 0; i < mean_.size(); ++i) {
      if (std::abs(raw[i]) > kLargeObs && std::abs(raw[i]) > std::abs(large_obs_value_)) {
        large_obs_index_ = static_cast<int>(i);
        large_obs_value_ = raw[i];
      }
    }
    if (config_.obs_scaling == ObsScaling::automatic && large_obs_index_ >= 0) auto_running_ = true;
  }
  if (!counts_statistics()) return;
  ++count_;
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    const double delta = raw[i] - mean_[i];
    mean_[i] += delta / static_cast<double>(count_);
    m2_[i] += delta * (raw[i] - mean_[i]);
  }
}

void InputScaler::observe_reward(double raw) {
  if (!warming_up()) return;
  ++reward_count_;
  reward_sum_sq_ += raw * raw;
  if (std::abs(raw) > std::abs(large_reward_)) large_reward_ = raw;
}

std::optional<std::string> InputScaler::end_warmup() {
  if (!warming_up()) return std::nullopt;
  warmup_done_ = true;
  std::string said;
  if (config_.obs_scaling == ObsScaling::automatic && auto_running_) {
    said = "observation " + std::to_string(large_obs_index_) + " reached " + short_number(large_obs_value_) +
           ", far from order 1: this session (obs_scaling auto) scales every observation by the mean and std of the " +
           std::to_string(count_) + " it saw before learning started, held from now on; set obs_scaling running, "
           "or range with obs_low/obs_high, to choose yourself";
  }
  const double scale = static_cast<double>(config_.reward_scale);
  const double rms = reward_count_ > 0 ? std::sqrt(reward_sum_sq_ / static_cast<double>(reward_count_)) * scale : 0.0;
  if (config_.reward_scaling == RewardScaling::warmup && rms > 0.0) {
    auto_reward_factor_ = 1.0 / rms;  // asked for: nothing to tell
  } else if (config_.reward_scaling == RewardScaling::automatic && rms > 0.0 &&
             std::abs(large_reward_ * scale) > kLargeReward) {
    auto_reward_factor_ = 1.0 / rms;
    if (!said.empty()) said += "; ";
    said += "a reward of " + short_number(large_reward_) +
            " is far from order 1: this session (reward_scaling auto) divides its rewards by " + short_number(rms / scale) +
            ", the root mean square of the " + std::to_string(reward_count_) +
            " before learning started; set reward_scale and reward_scaling fixed to choose yourself";
  }
  if (said.empty()) return std::nullopt;
  return said;
}

double InputScaler::spread(std::size_t i) const {
  if (count_ < 2) return 1.0;
  // A constant signal has no spread: a floor relative to its size keeps it finite.
  return std::max(std::sqrt(m2_[i] / static_cast<double>(count_)), 1e-8 * std::max(1.0, std::abs(mean_[i])));
}

std::vector<double> InputScaler::std() const {
  std::vector<double> out(mean_.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = spread(i);
  return out;
}

double InputScaler::scaled(std::size_t i, double x) const {
  switch (mode()) {
    case ObsScaling::automatic:
    case ObsScaling::none:
      return x;
    case ObsScaling::range: {
      const double lo = config_.obs_low[i], hi = config_.obs_high[i];
      return 2.0 * (x - lo) / (hi - lo) - 1.0;
    }
    case ObsScaling::running:
      break;
  }
  return (x - mean_[i]) / spread(i);
}

void InputScaler::scale_into(std::span<const double> raw, std::span<float> out) const {
  // Unscaled, values reach the core as sent, within its own limit: an auto session that has
  // not (yet) seen a large observation takes raw ones up to 1e30 (to see them), but acts
  // on at most the core's.
  const double clip = mode() != ObsScaling::none ? static_cast<double>(config_.obs_clip) : kMaxCoreSignal;
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    out[i] = static_cast<float>(std::clamp(scaled(i, raw[i]), -clip, clip));
  }
}

std::vector<float> InputScaler::scale(std::span<const double> raw) const {
  std::vector<float> out(mean_.size());
  scale_into(raw, out);
  return out;
}

std::optional<std::string> InputScaler::check_unscaled(std::span<const double> obs, double reward) {
  if (warned_ || !config_.warn_unscaled) return std::nullopt;
  std::string what;
  if (mode() == ObsScaling::none && !(config_.obs_scaling == ObsScaling::automatic && warming_up())) {
    for (std::size_t i = 0; i < obs.size() && what.empty(); ++i) {
      if (std::abs(obs[i]) > kLargeObs) {
        what = "observation " + std::to_string(i) + " reached " + short_number(obs[i]) +
               ", far from order 1, and this session does not scale its observations (" +
               (config_.obs_scaling == ObsScaling::automatic ? "obs_scaling auto saw only small ones before learning "
                                                                "started"
                                                              : "obs_scaling none") +
               "): the nets learn poorly from such inputs; create the session with obs_scaling running, or range "
               "with obs_low/obs_high";
      }
    }
  }
  const bool reward_decided = config_.reward_scaling == RewardScaling::fixed || !warming_up();
  if (what.empty() && reward_decided && std::abs(scale_reward(reward)) > kLargeReward) {
    what = "a reward of " + short_number(reward) +
           (reward_factor() == 1.0 ? "" : " (scaled: " + short_number(scale_reward(reward)) + ")") +
           " is far from order 1: set reward_scale so typical rewards are within about ±10";
  }
  if (what.empty()) return std::nullopt;
  warned_ = true;
  return what;
}

void InputScaler::save_state(nn::StateWriter& out) const {
  out.u64(mean_.size());
  out.i64(count_);
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    out.f64(mean_[i]);
    out.f64(m2_[i]);
  }
  out.u64(warmup_done_ ? 1 : 0);
  out.u64(auto_running_ ? 1 : 0);
  out.i64(large_obs_index_);
  out.f64(large_obs_value_);
  out.i64(reward_count_);
  out.f64(reward_sum_sq_);
  out.f64(large_reward_);
  out.f64(auto_reward_factor_);
}

void InputScaler::load_state(nn::StateReader& in) {
  if (const std::uint64_t n = in.u64(); n != mean_.size()) {
    throw std::runtime_error("input scaling state has " + std::to_string(n) + " signals, this session " +
                             std::to_string(mean_.size()));
  }
  count_ = in.i64();
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    mean_[i] = in.f64();
    m2_[i] = in.f64();
    if (!std::isfinite(mean_[i]) || !std::isfinite(m2_[i]) || m2_[i] < 0.0) {
      throw std::runtime_error("input scaling state of signal " + std::to_string(i) + " is not a mean and a variance");
    }
  }
  if (count_ < 0) throw std::runtime_error("input scaling state counts a negative number of observations");
  if (in.format() < kFormatScalingWarmup) {  // no warm-up then: done, nothing decided
    warmup_done_ = true;
    return;
  }
  warmup_done_ = in.u64() != 0;
  auto_running_ = in.u64() != 0;
  large_obs_index_ = static_cast<int>(in.i64());
  large_obs_value_ = in.f64();
  reward_count_ = in.i64();
  reward_sum_sq_ = in.f64();
  large_reward_ = in.f64();
  auto_reward_factor_ = in.f64();
  if (large_obs_index_ < -1 || large_obs_index_ >= static_cast<int>(mean_.size()) || !std::isfinite(large_obs_value_) ||
      reward_count_ < 0 || !std::isfinite(reward_sum_sq_) || reward_sum_sq_ < 0.0 || !std::isfinite(large_reward_) ||
      !std::isfinite(auto_reward_factor_) || auto_reward_factor_ <= 0.0) {
    throw std::runtime_error("input scaling state holds an impossible warm-up");
  }
}

}  // namespace tcrl::agents
