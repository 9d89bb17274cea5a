// A session's inputs on their way to its agent. Every raw observation counts into the input
// statistics (agents/input_scaler.h); during the warm-up (the env steps before learning
// starts) transitions wait here raw, and when it ends they go to the agent scaled with the
// statistics that then hold, so every transition the agent stores is scaled the same way.
// Used by the server's sessions and by tcrl-train alike.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "agents/action.h"
#include "agents/input_scaler.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// A transition as the plant sent it. stream says whose: 0 for transitions sent with
// observe (history, imports), and from 1 on the session's actor streams in the order they
// first stepped, so consecutive transitions of one stream can be told apart from others
// interleaved with them.
struct RawTransition {
  std::vector<double> obs;
  Action action;
  double reward = 0.0;
  std::vector<double> next_obs;
  bool terminated = false;
  bool truncated = false;
  std::uint32_t stream = 0;
};

// A transition as the nets see it: scaled.
struct ScaledTransition {
  std::vector<float> obs;
  Action action;
  float reward = 0.0f;
  std::vector<float> next_obs;
  bool terminated = false;
  bool truncated = false;
  std::uint32_t stream = 0;
};

class ScaledFeed {
 public:
  // warmup_steps: the agent's learning_starts. Throws ConfigError as InputScaler does.
  ScaledFeed(const InputConfig& config, int obs_dim, std::int64_t warmup_steps);

  const InputScaler& scaler() const { return scaler_; }
  // An episode's first observation: counted into the statistics.
  void begin_episode(std::span<const double> obs);
  // One transition. Returns those now ready for the agent, in order and scaled: none
  // during the warm-up, every held one when it ends, then each as it comes.
  std::vector<ScaledTransition> add(const RawTransition& raw);
  // What the user should hear of the inputs (auto scaling decided, a signal far from
  // order 1 on an unscaled session), once each, or nothing.
  std::optional<std::string> take_notice();
  std::size_t held() const { return held_.size(); }
  // Bytes a warm-up of warmup_steps transitions holds at most.
  static double memory_bytes(int obs_dim, int continuous_dim, std::int64_t warmup_steps);

  // The statistics and the held transitions. load_state checks what it reads as if it came
  // from the network and throws std::runtime_error when anything is off.
  void save_state(nn::StateWriter& out) const;
  void load_state(nn::StateReader& in, const ActionSpace& space);

 private:
  ScaledTransition scaled(const RawTransition& raw) const;
  // Adds notice to what the feed has to say (nothing said is lost before take_notice).
  void say(std::optional<std::string> notice);

  InputScaler scaler_;
  std::int64_t seen_ = 0;  // transitions added
  std::vector<RawTransition> held_;
  std::optional<std::string> notice_;
};

}  // namespace tcrl::agents
