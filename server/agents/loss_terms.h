// The values of one gradient step's loss terms.
#pragma once

#include <cmath>

namespace tcrl::agents {

struct LossTerms {
  float td = 0.0f;  // TD (critic) loss
  float tc = 0.0f;  // temporal-consistency loss; 0 without TC

  bool finite() const { return std::isfinite(td) && std::isfinite(tc); }
};

}  // namespace tcrl::agents
