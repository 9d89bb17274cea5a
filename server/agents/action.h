// Action spaces and actions. An action may carry a discrete part (a DQN head), a
// continuous part (a DDPG head), or both, so a hybrid agent fits the same types.
#pragma once

#include <vector>

namespace tcrl::agents {

// The kind of an action space: {n}, {low, high}, or both (hybrid).
enum class ActionKind { discrete, box, hybrid };

struct ActionSpace {
  int n = 0;                // number of discrete actions; 0 when there is no discrete part
  std::vector<float> low;   // box bounds of the continuous part; empty when there is none
  std::vector<float> high;

  static ActionSpace discrete(int n_actions) { return {n_actions, {}, {}}; }
  static ActionSpace box(std::vector<float> lo, std::vector<float> hi) {
    return {0, std::move(lo), std::move(hi)};
  }
  bool has_discrete() const { return n > 0; }
  bool has_continuous() const { return !low.empty(); }
  bool is_hybrid() const { return has_discrete() && has_continuous(); }
  int continuous_dim() const { return static_cast<int>(low.size()); }
  ActionKind kind() const {
    if (is_hybrid()) return ActionKind::hybrid;
    return has_discrete() ? ActionKind::discrete : ActionKind::box;
  }
};

struct Action {
  int discrete = -1;              // index in [0, n) when the space has a discrete part
  std::vector<float> continuous;  // one value per box dimension, inside [low, high]
};

// Throws ConfigError (field "action") when a space is empty or its bounds are not finite
// with low < high.
void validate(const ActionSpace& space);

}  // namespace tcrl::agents
