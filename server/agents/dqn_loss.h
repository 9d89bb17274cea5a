// The DQN / TC-DQN loss of one mini-batch (docs/ALGORITHMS.md) and its gradient:
//   y_i  = r_i + gamma (1 - term_i) Q^-(s'_i, a'_i),  a' = argmax Q^- (or argmax Q: double DQN)
//   L_TD = mean_i l(Q(s_i, a_i) - y_i)
//   L_TC = 1/2 mean_i (Q(s'_i, a*_i) - Q^-(s'_i, a*_i))^2,  a* = argmax Q^-(s'_i, .)
//   L_BC = mean_i [max_a (Q(s_i, a) + m [a != a_i]) - Q(s_i, a_i)]   (DQfD's large margin m)
//   L    = L_TD + lambda L_TC + w_BC L_BC
// With TC or double DQN one forward/backward pass of the online net covers [s; s'].
#pragma once

#include <optional>

#include "agents/loss_terms.h"
#include "agents/replay_buffer.h"
#include "nn/loss.h"
#include "nn/mlp.h"

namespace tcrl::agents {

struct DqnLossSettings {
  float gamma = 0.99f;
  nn::LossKind loss = nn::LossKind::huber;
  float huber_delta = 1.0f;
  bool double_dqn = false;
  std::optional<float> tc_weight;  // lambda; none for plain DQN
  float bc_weight = 0.0f;          // w_BC; 0: no behaviour cloning
  float bc_margin = 0.8f;          // m
};

class DqnLoss {
 public:
  DqnLoss(int batch, int n_actions);

  // Forward passes of target (over s') and online, the loss terms, and one backward pass
  // that leaves dL/dtheta in online's gradients. online needs room for 2 * batch rows
  // when TC or double DQN is on.
  LossTerms compute(nn::Mlp& online, nn::Mlp& target, const ReplayBatch& batch,
                    const DqnLossSettings& settings);

 private:
  nn::Matrix d_q_;        // dL/dQ for the stacked rows
  nn::Vector error_;      // Q(s, a) - y
  nn::Vector loss_grad_;  // dL_TD/dQ(s, a)
  Eigen::VectorXi a_star_;
};

}  // namespace tcrl::agents
