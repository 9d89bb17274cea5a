#include "agents/dqn_loss.h"

namespace tcrl::agents {
namespace {

int argmax_row(const nn::ConstMatrixMap& m, Eigen::Index row) {
  Eigen::Index best = 0;
  m.row(row).maxCoeff(&best);
  return static_cast<int>(best);
}

}  // namespace

DqnLoss::DqnLoss(int batch, int n_actions)
    : d_q_(2 * batch, n_actions), error_(batch), loss_grad_(batch), a_star_(batch) {}

LossTerms DqnLoss::compute(nn::Mlp& online, nn::Mlp& target, const ReplayBatch& batch,
                           const DqnLossSettings& settings) {
  const int n = batch.size();
  const bool stacked = settings.tc_weight.has_value() || settings.double_dqn;
  const int rows = stacked ? 2 * n : n;
  const nn::ConstMatrixMap q_next_target = target.forward(batch.next_obs());
  const nn::ConstMatrixMap q = online.forward(nn::top_rows(batch.states, rows));

  for (int i = 0; i < n; ++i) {
    a_star_[i] = argmax_row(q_next_target, i);
    const int a_next = settings.double_dqn ? argmax_row(q, n + i) : a_star_[i];
    const float y =
        batch.reward[i] + settings.gamma * batch.not_terminal[i] * q_next_target(i, a_next);
    error_[i] = q(i, batch.discrete[i]) - y;
  }
  LossTerms terms;
  terms.td = nn::regression_loss(settings.loss, settings.huber_delta, error_, loss_grad_);

  auto d_q = d_q_.topRows(rows);
  d_q.setZero();
  for (int i = 0; i < n; ++i) d_q(i, batch.discrete[i]) = loss_grad_[i];
  if (settings.tc_weight) {
    double sum_sq = 0.0;
    for (int i = 0; i < n; ++i) {
      const float diff = q(n + i, a_star_[i]) - q_next_target(i, a_star_[i]);
      sum_sq += double(diff) * diff;
      d_q(n + i, a_star_[i]) = *settings.tc_weight * diff / n;
    }
    terms.tc = static_cast<float>(0.5 * sum_sq / n);
  }
  if (settings.bc_weight > 0.0f) {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const int shown = batch.discrete[i];
      int lead = shown;
      float lead_value = q(i, shown);
      for (int a = 0; a < q.cols(); ++a) {
        const float value = q(i, a) + (a == shown ? 0.0f : settings.bc_margin);
        if (value > lead_value) {
          lead = a;
          lead_value = value;
        }
      }
      sum += lead_value - q(i, shown);
      if (lead != shown) {
        d_q(i, lead) += settings.bc_weight / n;
        d_q(i, shown) -= settings.bc_weight / n;
      }
    }
    terms.bc = static_cast<float>(sum / n);
  }
  // Double DQN without TC only reads the s' rows: their gradient is zero, so backward skips them.
  online.backward(nn::top_rows(d_q_, settings.tc_weight ? rows : n));
  return terms;
}

}  // namespace tcrl::agents
