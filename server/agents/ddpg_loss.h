// The DDPG / TC-DDPG losses of one mini-batch (docs/ALGORITHMS.md) and their gradients.
// Critic, given target actions a~' (noisy and clipped for TC-DDPG):
//   y_i  = r_i + gamma (1 - term_i) Q^-(s'_i, a~'_i)
//          (twin_critics: the smaller of the two target critics' Q^-(s'_i, a~'_i))
//   L_Q  = mean_i (Q(s_i, a_i) - y_i)^2
//   L_TC = 1/2 mean_i (Q(s'_i, a~'_i) - Q^-(s'_i, a~'_i))^2,   L = L_Q + lambda L_TC
// with one stacked critic pass over [s, a; s', a~'] when TC is on.
// Actor: L_mu = -mean_i Q(s_i, mu(s_i)), chained through the critic's input; with behaviour
// cloning (TD3+BC) L_mu = -mean_i Q(s_i, mu(s_i)) / mean_i |Q(s_i, mu(s_i))|
//                       + w_BC mean_i |u(s_i) - u_i|^2,
// u the actor's output in half-ranges ([-1, 1]) and u_i the replay's action in the same units,
// the normaliser held constant.
#pragma once

#include <optional>
#include <utility>

#include "agents/action_box.h"
#include "agents/loss_terms.h"
#include "agents/replay_buffer.h"
#include "nn/mlp.h"

namespace tcrl::agents {

class DdpgLoss {
 public:
  DdpgLoss(int batch, int obs_dim, int action_dim);

  // Leaves dL/dtheta in critic's gradients. critic needs room for 2 * batch rows with TC.
  LossTerms critic(nn::Mlp& critic, nn::Mlp& target_critic, const ReplayBatch& batch,
                   const nn::Matrix& target_action, float gamma, std::optional<float> tc_weight);
  // Clipped double-Q: both critics regress on y from the smaller of the two targets'
  // values (each target evaluated once); each critic's L_TC is against its own target.
  // Leaves each critic's gradients in it; returns {critic's terms, twin's terms}.
  std::pair<LossTerms, LossTerms> twin_critics(nn::Mlp& critic, nn::Mlp& target_critic, nn::Mlp& twin,
                                               nn::Mlp& twin_target, const ReplayBatch& batch,
                                               const nn::Matrix& target_action, float gamma,
                                               std::optional<float> tc_weight);

  // Leaves dL_mu/dphi in actor's gradients; critic's parameter gradients are untouched.
  // Returns L_mu. bc_weight is w_BC (0: no behaviour cloning).
  float actor(nn::Mlp& actor, nn::Mlp& critic, const ReplayBatch& batch, const ActionBox& box, float bc_weight = 0.0f);

 private:
  // [s, a; s', a~'] into critic_input_
  void fill_inputs(const ReplayBatch& batch, const nn::Matrix& target_action);
  // Q^-(s', a~') of a target critic over the first n rows of s', into out
  void target_values(nn::Mlp& target_critic, int n, nn::Vector& out);
  // L_Q with y = r + gamma (1 - term) bootstrap, and L_TC against own_next_target
  LossTerms regress(nn::Mlp& critic, const ReplayBatch& batch, const nn::Vector& bootstrap,
                    const nn::Vector& own_next_target, float gamma, std::optional<float> tc_weight);

  int obs_dim_;
  int action_dim_;
  nn::Matrix critic_input_;   // 2n x (obs_dim + action_dim): [s, a] then [s', a~']
  nn::Matrix policy_action_;  // n x action_dim
  nn::Matrix d_critic_;       // 2n x 1
  nn::Matrix d_actor_;        // n x action_dim
  nn::Matrix unit_action_;    // n x action_dim: the actor's output, in half-ranges
  nn::Vector next_target_;       // n: Q^-(s', a~')
  nn::Vector twin_next_target_;  // n: the twin target's
  nn::Vector bootstrap_;         // n: the smaller of the two
  nn::Vector error_;
  nn::Vector loss_grad_;
};

}  // namespace tcrl::agents
