#include "agents/frozen_policy.h"

namespace tcrl::agents {

FrozenPolicy::FrozenPolicy(const Policy& policy, const InputScaler& scaler)
    : scaler_(std::make_unique<InputScaler>(scaler)), policy_(policy.clone()) {
  policy_->set_input_scaler(scaler_.get());
}

void FrozenPolicy::save_state(nn::StateWriter& out) const {
  scaler_->save_state(out);
  policy_->save_nets(out);
}

void FrozenPolicy::load_state(nn::StateReader& in) {
  scaler_->load_state(in);
  policy_->load_nets(in);
}

}  // namespace tcrl::agents
