#include "agents/ddpg_loss.h"

#include <algorithm>

#include "nn/loss.h"

namespace tcrl::agents {

DdpgLoss::DdpgLoss(int batch, int obs_dim, int action_dim)
    : obs_dim_(obs_dim),
      action_dim_(action_dim),
      critic_input_(2 * batch, obs_dim + action_dim),
      policy_action_(batch, action_dim),
      d_critic_(2 * batch, 1),
      d_actor_(batch, action_dim),
      next_target_(batch),
      twin_next_target_(batch),
      bootstrap_(batch),
      error_(batch),
      loss_grad_(batch) {}

void DdpgLoss::fill_inputs(const ReplayBatch& batch, const nn::Matrix& target_action) {
  const int n = batch.size();
  critic_input_.topRows(n).leftCols(obs_dim_) = batch.obs();
  critic_input_.topRows(n).rightCols(action_dim_) = batch.continuous;
  critic_input_.middleRows(n, n).leftCols(obs_dim_) = batch.next_obs();
  critic_input_.middleRows(n, n).rightCols(action_dim_) = target_action;
}

void DdpgLoss::target_values(nn::Mlp& target_critic, int n, nn::Vector& out) {
  const nn::ConstMatrixMap next_input(critic_input_.data() + critic_input_.cols() * n, n, critic_input_.cols());
  out.head(n) = target_critic.forward(next_input).col(0);
}

LossTerms DdpgLoss::critic(nn::Mlp& critic, nn::Mlp& target_critic, const ReplayBatch& batch,
                           const nn::Matrix& target_action, float gamma, std::optional<float> tc_weight) {
  fill_inputs(batch, target_action);
  target_values(target_critic, batch.size(), next_target_);
  return regress(critic, batch, next_target_, next_target_, gamma, tc_weight);
}

std::pair<LossTerms, LossTerms> DdpgLoss::twin_critics(nn::Mlp& critic, nn::Mlp& target_critic, nn::Mlp& twin,
                                                       nn::Mlp& twin_target, const ReplayBatch& batch,
                                                       const nn::Matrix& target_action, float gamma,
                                                       std::optional<float> tc_weight) {
  const int n = batch.size();
  fill_inputs(batch, target_action);
  target_values(target_critic, n, next_target_);
  target_values(twin_target, n, twin_next_target_);
  bootstrap_.head(n) = next_target_.head(n).cwiseMin(twin_next_target_.head(n));
  LossTerms first = regress(critic, batch, bootstrap_, next_target_, gamma, tc_weight);
  return {first, regress(twin, batch, bootstrap_, twin_next_target_, gamma, tc_weight)};
}

LossTerms DdpgLoss::regress(nn::Mlp& critic, const ReplayBatch& batch, const nn::Vector& bootstrap,
                            const nn::Vector& own_next_target, float gamma, std::optional<float> tc_weight) {
  const int n = batch.size();
  const int rows = tc_weight ? 2 * n : n;
  const nn::ConstMatrixMap q = critic.forward(nn::top_rows(critic_input_, rows));

  for (int i = 0; i < n; ++i) {
    const float y = batch.reward[i] + gamma * batch.not_terminal[i] * bootstrap[i];
    error_[i] = q(i, 0) - y;
  }
  LossTerms terms;
  terms.td = nn::regression_loss(nn::LossKind::mse, 1.0f, error_, loss_grad_);
  d_critic_.col(0).head(n) = loss_grad_;
  if (tc_weight) {
    double sum_sq = 0.0;
    for (int i = 0; i < n; ++i) {
      const float diff = q(n + i, 0) - own_next_target[i];
      sum_sq += double(diff) * diff;
      d_critic_(n + i, 0) = *tc_weight * diff / n;
    }
    terms.tc = static_cast<float>(0.5 * sum_sq / n);
  }
  critic.backward(nn::top_rows(d_critic_, rows));
  return terms;
}

float DdpgLoss::actor(nn::Mlp& actor, nn::Mlp& critic, const ReplayBatch& batch,
                      const ActionBox& box, float bc_weight) {
  const int n = batch.size();
  policy_action_ = actor.forward(batch.obs());
  if (bc_weight > 0.0f) unit_action_ = policy_action_;
  box.to_action_units(policy_action_);
  critic_input_.topRows(n).leftCols(obs_dim_) = batch.obs();
  critic_input_.topRows(n).rightCols(action_dim_) = policy_action_;
  const nn::ConstMatrixMap q = critic.forward(nn::top_rows(critic_input_, n));
  const float objective = q.mean();
  // With behaviour cloning the value term is scale-free (TD3+BC), so w_BC means the same
  // whatever the rewards' size.
  const float value_scale = bc_weight > 0.0f ? 1.0f / std::max(q.array().abs().mean(), 1e-6f) : 1.0f;
  d_critic_.topRows(n).setConstant(-value_scale / n);
  const nn::ConstMatrixMap d_input = critic.backward(nn::top_rows(d_critic_, n), nn::Gradients::input);
  d_actor_ = d_input.rightCols(action_dim_);
  d_actor_.array().rowwise() *= box.half_range.array();
  float cloning = 0.0f;
  if (bc_weight > 0.0f) {
    // the gap to the replay's actions, both in half-ranges; its gradient in the actor's units
    unit_action_.array() -= (batch.continuous.topRows(n).rowwise() - box.center).array().rowwise() /
                            box.half_range.array();
    cloning = unit_action_.squaredNorm() / n;
    d_actor_ += (2.0f * bc_weight / n) * unit_action_;
  }
  actor.backward(d_actor_);
  return -objective * value_scale + bc_weight * cloning;
}

}  // namespace tcrl::agents
