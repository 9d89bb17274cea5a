#include "agents/action.h"

#include <cmath>
#include <string>

#include "agents/settings.h"

namespace tcrl::agents {

void validate(const ActionSpace& space) {
  if (space.n < 0) throw ConfigError("action", "action n = " + std::to_string(space.n) + " is negative");
  if (space.low.size() != space.high.size()) {
    throw ConfigError("action", "action low has " + std::to_string(space.low.size()) +
                                    " values but high has " + std::to_string(space.high.size()));
  }
  if (space.n == 0 && space.low.empty()) {
    throw ConfigError("action", "action space is empty: expected n >= 1 or low/high bounds");
  }
  for (std::size_t i = 0; i < space.low.size(); ++i) {
    const float lo = space.low[i];
    const float hi = space.high[i];
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
      throw ConfigError("action", "action bounds [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                      "] at index " + std::to_string(i) +
                                      " are invalid: expected finite low < high");
    }
  }
}

}  // namespace tcrl::agents
