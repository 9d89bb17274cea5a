// When gradient steps are due; shared by every agent.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace tcrl::agents {

// Gradient steps owed after env_steps transitions: updates_per_step per env step from the
// step at which both learning_starts and batch transitions exist, minus those already done.
inline std::int64_t gradient_steps_owed(std::int64_t env_steps, int learning_starts, int batch,
                                        float updates_per_step, std::int64_t gradient_steps) {
  const std::int64_t first = std::max<std::int64_t>({learning_starts, batch, 1});
  if (env_steps < first) return 0;
  const auto total = static_cast<std::int64_t>(
      std::floor(static_cast<double>(env_steps - first + 1) * updates_per_step));
  return std::max<std::int64_t>(0, total - gradient_steps);
}

}  // namespace tcrl::agents
