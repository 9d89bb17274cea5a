#include "agents/ddpg_loss.h"

#include "nn/loss.h"

namespace tcrl::agents {

DdpgLoss::DdpgLoss(int batch, int obs_dim, int action_dim)
    : obs_dim_(obs_dim),
      action_dim_(action_dim),
      critic_input_(2 * batch, obs_dim + action_dim),
      policy_action_(batch, action_dim),
      d_critic_(2 * batch, 1),
      d_actor_(batch, action_dim),
      bootstrap_(batch),
      error_(batch),
      loss_grad_(batch) {}

LossTerms DdpgLoss::critic(nn::Mlp& critic, nn::Mlp& target_critic, const ReplayBatch& batch,
                           const nn::Matrix& target_action, float gamma,
                           std::optional<float> tc_weight, nn::Mlp* twin_target) {
  const int n = batch.size();
  critic_input_.topRows(n).leftCols(obs_dim_) = batch.obs();
  critic_input_.topRows(n).rightCols(action_dim_) = batch.continuous;
  critic_input_.middleRows(n, n).leftCols(obs_dim_) = batch.next_obs();
  critic_input_.middleRows(n, n).rightCols(action_dim_) = target_action;

  const nn::ConstMatrixMap next_input(critic_input_.data() + critic_input_.cols() * n, n, critic_input_.cols());
  const nn::ConstMatrixMap q_next_target = target_critic.forward(next_input);
  bootstrap_.head(n) = q_next_target.col(0);
  if (twin_target) bootstrap_.head(n) = bootstrap_.head(n).cwiseMin(twin_target->forward(next_input).col(0));
  const int rows = tc_weight ? 2 * n : n;
  const nn::ConstMatrixMap q = critic.forward(nn::top_rows(critic_input_, rows));

  for (int i = 0; i < n; ++i) {
    const float y = batch.reward[i] + gamma * batch.not_terminal[i] * bootstrap_[i];
    error_[i] = q(i, 0) - y;
  }
  LossTerms terms;
  terms.td = nn::regression_loss(nn::LossKind::mse, 1.0f, error_, loss_grad_);
  d_critic_.col(0).head(n) = loss_grad_;
  if (tc_weight) {
    double sum_sq = 0.0;
    for (int i = 0; i < n; ++i) {
      const float diff = q(n + i, 0) - q_next_target(i, 0);
      sum_sq += double(diff) * diff;
      d_critic_(n + i, 0) = *tc_weight * diff / n;
    }
    terms.tc = static_cast<float>(0.5 * sum_sq / n);
  }
  critic.backward(nn::top_rows(d_critic_, rows));
  return terms;
}

float DdpgLoss::actor(nn::Mlp& actor, nn::Mlp& critic, const ReplayBatch& batch,
                      const ActionBox& box) {
  const int n = batch.size();
  policy_action_ = actor.forward(batch.obs());
  box.to_action_units(policy_action_);
  critic_input_.topRows(n).leftCols(obs_dim_) = batch.obs();
  critic_input_.topRows(n).rightCols(action_dim_) = policy_action_;
  const float objective = critic.forward(nn::top_rows(critic_input_, n)).mean();
  d_critic_.topRows(n).setConstant(-1.0f / n);
  const nn::ConstMatrixMap d_input = critic.backward(nn::top_rows(d_critic_, n), nn::Gradients::input);
  d_actor_ = d_input.rightCols(action_dim_);
  d_actor_.array().rowwise() *= box.half_range.array();
  actor.backward(d_actor_);
  return -objective;
}

}  // namespace tcrl::agents
