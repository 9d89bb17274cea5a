#include "agents/input_scaler.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "agents/settings.h"

namespace tcrl::agents {
namespace {

// The float32 core's own limit on a raw signal (proto::kMaxMagnitude) and what scaled
// sessions take instead.
constexpr double kCoreMagnitude = 1e6;
constexpr double kRawMagnitude = 1e30;
// Beyond this an unscaled signal is reported as far from order 1.
constexpr double kOrderOne = 100.0;

std::string short_number(double d) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", d);
  return text;
}

}  // namespace

const char* obs_scaling_name(ObsScaling scaling) {
  switch (scaling) {
    case ObsScaling::running:
      return "running";
    case ObsScaling::range:
      return "range";
    case ObsScaling::none:
      break;
  }
  return "none";
}

InputScaler::InputScaler(const InputConfig& config, int obs_dim)
    : config_(config), mean_(static_cast<std::size_t>(obs_dim), 0.0), m2_(static_cast<std::size_t>(obs_dim), 0.0) {
  if (config_.obs_scaling == ObsScaling::range && static_cast<int>(config_.obs_low.size()) != obs_dim) {
    throw ConfigError("obs_low", "obs_low and obs_high have " + std::to_string(config_.obs_low.size()) +
                                     " values, obs_dim is " + std::to_string(obs_dim));
  }
}

double InputScaler::max_raw_obs() const {
  return config_.obs_scaling == ObsScaling::none ? kCoreMagnitude : kRawMagnitude;
}

bool InputScaler::frozen() const { return config_.obs_freeze_after > 0 && count_ >= config_.obs_freeze_after; }

void InputScaler::observe(std::span<const double> raw) {
  if (config_.obs_scaling != ObsScaling::running || frozen()) return;
  ++count_;
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    const double delta = raw[i] - mean_[i];
    mean_[i] += delta / static_cast<double>(count_);
    m2_[i] += delta * (raw[i] - mean_[i]);
  }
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
  switch (config_.obs_scaling) {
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
  const double clip = config_.obs_clip;
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    const double v = scaled(i, raw[i]);
    out[i] = static_cast<float>(config_.obs_scaling == ObsScaling::none ? v : std::clamp(v, -clip, clip));
  }
}

std::vector<float> InputScaler::scale(std::span<const double> raw) const {
  std::vector<float> out(mean_.size());
  scale_into(raw, out);
  return out;
}

std::optional<std::string> InputScaler::check_unscaled(std::span<const double> obs, double reward) {
  if (warned_) return std::nullopt;
  std::string what;
  if (config_.obs_scaling == ObsScaling::none) {
    for (std::size_t i = 0; i < obs.size() && what.empty(); ++i) {
      if (std::abs(obs[i]) > kOrderOne) {
        what = "observation " + std::to_string(i) + " reached " + short_number(obs[i]) +
               ", far from order 1, and this session does not scale its observations: the nets learn poorly "
               "from such inputs; create the session with obs_scaling running, or range with obs_low/obs_high";
      }
    }
  }
  if (what.empty() && std::abs(scale_reward(reward)) > kOrderOne) {
    what = "a reward of " + short_number(reward) +
           (config_.reward_scale == 1.0f ? "" : " (scaled: " + short_number(scale_reward(reward)) + ")") +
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
}

}  // namespace tcrl::agents
