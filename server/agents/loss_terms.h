// The values of one gradient step's loss terms.
#pragma once

#include <cmath>

namespace tcrl::agents {

struct LossTerms {
  float td = 0.0f;  // TD (critic) loss
  float tc = 0.0f;  // temporal-consistency loss; 0 without TC
  float bc = 0.0f;  // behaviour-cloning loss; 0 without it

  bool finite() const { return std::isfinite(td) && std::isfinite(tc) && std::isfinite(bc); }
};

}  // namespace tcrl::agents
