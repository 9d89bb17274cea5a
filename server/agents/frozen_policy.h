// A policy held still: a copy of an acting policy (its nets, exploration and generators)
// with a copy of the input scaling it acts through, so it acts later exactly as the
// original did at the moment it was taken, whatever the session learns meanwhile. A
// session's evaluation rounds act with one, and it keeps the best of them (the kept best
// policy: service/session_learning.h).
#pragma once

#include <memory>

#include "agents/input_scaler.h"
#include "agents/policy.h"

namespace tcrl::agents {

class FrozenPolicy {
 public:
  // Copies policy and scaler (the one policy acts through).
  FrozenPolicy(const Policy& policy, const InputScaler& scaler);
  FrozenPolicy(const FrozenPolicy& other) : FrozenPolicy(*other.policy_, *other.scaler_) {}
  FrozenPolicy& operator=(const FrozenPolicy&) = delete;

  Policy& policy() { return *policy_; }
  const Policy& policy() const { return *policy_; }
  const InputScaler& scaler() const { return *scaler_; }

  // The nets and the scaling, for a checkpoint. load_state reads them into a FrozenPolicy
  // of the same session's shapes; throws std::runtime_error when they do not fit.
  void save_state(nn::StateWriter& out) const;
  void load_state(nn::StateReader& in);

 private:
  std::unique_ptr<InputScaler> scaler_;  // before policy_, which points at it
  std::unique_ptr<Policy> policy_;
};

}  // namespace tcrl::agents
