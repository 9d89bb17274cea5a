// What one environment step returns, Gymnasium-style.
#pragma once

#include <array>
#include <cstddef>

namespace tcrl::envs {

template <std::size_t ObsDim>
struct StepResult {
  std::array<double, ObsDim> obs;
  double reward = 0.0;
  bool terminated = false;  // the episode ended inside the MDP (the pole fell)
  bool truncated = false;   // the time limit was reached; the state is not terminal
};

}  // namespace tcrl::envs
