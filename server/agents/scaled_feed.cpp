#include "agents/scaled_feed.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace tcrl::agents {
namespace {

void write_values(nn::StateWriter& out, const std::vector<double>& values) {
  for (double v : values) out.f64(v);
}

std::vector<double> read_values(nn::StateReader& in, std::size_t n) {
  std::vector<double> values(n);
  for (double& v : values) {
    v = in.f64();
    if (!std::isfinite(v)) throw std::runtime_error("a held warm-up transition has an observation that is not finite");
  }
  return values;
}

}  // namespace

ScaledFeed::ScaledFeed(const InputConfig& config, int obs_dim, std::int64_t warmup_steps)
    : scaler_(config, obs_dim, warmup_steps) {}

double ScaledFeed::memory_bytes(int obs_dim, int continuous_dim, std::int64_t warmup_steps) {
  const double per = sizeof(RawTransition) + 2.0 * obs_dim * sizeof(double) + continuous_dim * sizeof(float) + 64.0;
  return per * static_cast<double>(std::clamp<std::int64_t>(warmup_steps, 0, kMaxWarmupSteps));
}

void ScaledFeed::say(std::optional<std::string> notice) {
  if (!notice) return;
  notice_ = notice_ ? *notice_ + "; " + *notice : *notice;
}

void ScaledFeed::begin_episode(std::span<const double> obs) {
  scaler_.observe(obs);
  say(scaler_.check_unscaled(obs, 0.0));
}

ScaledTransition ScaledFeed::scaled(const RawTransition& raw) const {
  return {scaler_.scale(raw.obs), raw.action, static_cast<float>(scaler_.scale_reward(raw.reward)),
          scaler_.scale(raw.next_obs), raw.terminated, raw.truncated, raw.stream};
}

std::vector<ScaledTransition> ScaledFeed::add(const RawTransition& raw) {
  // Both ends are scaled with the same statistics, those that include next_obs.
  scaler_.observe(raw.next_obs);
  scaler_.observe_reward(raw.reward);
  ++seen_;
  say(scaler_.check_unscaled(raw.next_obs, raw.reward));
  std::vector<ScaledTransition> ready;
  if (scaler_.warming_up()) {
    if (seen_ < scaler_.warmup_steps()) {
      held_.push_back(raw);
      return ready;
    }
    say(scaler_.end_warmup());
    ready.reserve(held_.size() + 1);
    for (const RawTransition& t : held_) ready.push_back(scaled(t));
    held_.clear();
    held_.shrink_to_fit();
  }
  ready.push_back(scaled(raw));
  return ready;
}

std::optional<std::string> ScaledFeed::take_notice() { return std::exchange(notice_, std::nullopt); }

void ScaledFeed::save_state(nn::StateWriter& out) const {
  scaler_.save_state(out);
  out.i64(seen_);
  out.u64(held_.size());
  for (const RawTransition& t : held_) {
    write_values(out, t.obs);
    out.i64(t.action.discrete);
    out.u64(t.action.continuous.size());
    for (float a : t.action.continuous) out.f32(a);
    out.f64(t.reward);
    write_values(out, t.next_obs);
    out.u64((t.terminated ? 1 : 0) | (t.truncated ? 2 : 0));
  }
}

void ScaledFeed::load_state(nn::StateReader& in, const ActionSpace& space) {
  scaler_.load_state(in);
  held_.clear();
  if (in.format() < kFormatScalingWarmup) return;  // no warm-up then
  seen_ = in.i64();
  const std::uint64_t n = in.u64();
  if (seen_ < 0 || n > static_cast<std::uint64_t>(scaler_.warmup_steps()) || n > static_cast<std::uint64_t>(seen_) ||
      (n > 0 && !scaler_.warming_up())) {
    throw std::runtime_error("the input state holds " + std::to_string(n) + " warm-up transitions of " +
                             std::to_string(seen_) + ", more than its warm-up of " +
                             std::to_string(scaler_.warmup_steps()) + " steps can");
  }
  const std::size_t obs_dim = scaler_.mean().size();
  held_.reserve(n);
  for (std::uint64_t k = 0; k < n; ++k) {
    RawTransition t;
    t.obs = read_values(in, obs_dim);
    t.action.discrete = static_cast<int>(in.i64());
    if (space.has_discrete() ? (t.action.discrete < 0 || t.action.discrete >= space.n) : t.action.discrete != -1) {
      throw std::runtime_error("a held warm-up transition has a discrete action outside the action space");
    }
    if (in.u64() != static_cast<std::uint64_t>(space.continuous_dim())) {
      throw std::runtime_error("a held warm-up transition has a continuous action of another size");
    }
    t.action.continuous.resize(static_cast<std::size_t>(space.continuous_dim()));
    for (int d = 0; d < space.continuous_dim(); ++d) {
      const float a = in.f32();
      if (!(a >= space.low[d] && a <= space.high[d])) {
        throw std::runtime_error("a held warm-up transition has a continuous action outside the box");
      }
      t.action.continuous[static_cast<std::size_t>(d)] = a;
    }
    t.reward = in.f64();
    if (!std::isfinite(t.reward)) throw std::runtime_error("a held warm-up transition has a reward that is not finite");
    t.next_obs = read_values(in, obs_dim);
    const std::uint64_t flags = in.u64();
    if (flags > 3) throw std::runtime_error("a held warm-up transition has impossible end flags");
    t.terminated = (flags & 1) != 0;
    t.truncated = (flags & 2) != 0;
    held_.push_back(std::move(t));
  }
}

}  // namespace tcrl::agents
