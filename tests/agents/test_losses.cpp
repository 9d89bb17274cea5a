#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "agents/ddpg_loss.h"
#include "agents/dqn_loss.h"
#include "nn_test_util.h"

using namespace tcrl;
using agents::ReplayBatch;

namespace {

// Tanh hidden layers keep the losses smooth for finite differences.
nn::MlpSpec smooth(int n_in, int n_out, nn::Activation out = nn::Activation::identity) {
  return {n_in, {6, 5}, n_out, nn::Activation::tanh, out};
}

ReplayBatch random_batch(int n, int obs_dim, int n_actions, int action_dim, nn::Rng& rng) {
  ReplayBatch b;
  b.states = testing::random_matrix(2 * n, obs_dim, rng);
  b.reward = testing::random_matrix(n, 1, rng);
  b.not_terminal = nn::Vector::Ones(n);
  b.not_terminal[1] = 0.0f;  // one terminal transition
  b.discrete.resize(n_actions > 0 ? n : 0);
  for (Eigen::Index i = 0; i < b.discrete.size(); ++i) b.discrete[i] = static_cast<int>(i % n_actions);
  b.continuous = testing::random_matrix(n, action_dim, rng);
  return b;
}

// dL/dtheta of every online parameter against finite differences of the total loss.
void check_all(nn::Mlp& net, const std::function<double()>& total_loss) {
  total_loss();
  std::vector<nn::Matrix> grads;
  for (auto* p : net.parameters()) grads.push_back(p->grad);
  auto params = net.parameters();
  for (std::size_t i = 0; i < params.size(); ++i) {
    testing::check_gradient(params[i]->value, grads[i], total_loss);
  }
}

void check_dqn(agents::DqnLossSettings settings) {
  nn::Rng rng(21);
  const int n = 8, obs_dim = 3, n_actions = 3;
  nn::Mlp online(smooth(obs_dim, n_actions), 2 * n, rng);
  nn::Mlp target(smooth(obs_dim, n_actions), n, rng);
  const ReplayBatch batch = random_batch(n, obs_dim, n_actions, 0, rng);
  agents::DqnLoss loss(n, n_actions);
  const float lambda = settings.tc_weight.value_or(0.0f);
  check_all(online, [&] {
    const auto terms = loss.compute(online, target, batch, settings);
    return double(terms.td) + lambda * terms.tc + double(settings.bc_weight) * terms.bc;
  });
}

}  // namespace

TEST_CASE("the DQN Huber TD loss gradient matches finite differences", "[agents][gradient]") {
  check_dqn({0.9f, nn::LossKind::huber, 0.5f, false, std::nullopt});
}

TEST_CASE("the DQN MSE TD loss with double DQN matches finite differences", "[agents][gradient]") {
  check_dqn({0.9f, nn::LossKind::mse, 1.0f, true, std::nullopt});
}

TEST_CASE("the TC-DQN loss L_TD + lambda L_TC matches finite differences", "[agents][gradient]") {
  check_dqn({0.9f, nn::LossKind::huber, 1.0f, false, 0.7f});
}

TEST_CASE("DQfD's large-margin behaviour-cloning term matches finite differences", "[agents][gradient]") {
  agents::DqnLossSettings settings{0.9f, nn::LossKind::huber, 1.0f, false, 0.7f};
  settings.bc_weight = 0.6f;
  settings.bc_margin = 0.3f;
  check_dqn(settings);
}

TEST_CASE("the large margin is zero when the replay's action leads by the margin, and positive otherwise",
          "[agents]") {
  nn::Rng rng(5);
  const int n = 4, obs_dim = 2, n_actions = 3;
  nn::Mlp online(smooth(obs_dim, n_actions), 2 * n, rng);
  nn::Mlp target(smooth(obs_dim, n_actions), n, rng);
  ReplayBatch batch = random_batch(n, obs_dim, n_actions, 0, rng);
  agents::DqnLoss loss(n, n_actions);
  agents::DqnLossSettings settings{0.9f, nn::LossKind::mse, 1.0f, false, std::nullopt};
  settings.bc_weight = 1.0f;
  settings.bc_margin = 0.25f;
  const nn::Matrix q = online.forward(batch.obs());
  double expected = 0.0;
  for (int i = 0; i < n; ++i) {
    double lead = q(i, batch.discrete[i]);
    for (int a = 0; a < n_actions; ++a) {
      if (a != batch.discrete[i]) lead = std::max(lead, double(q(i, a)) + 0.25);
    }
    expected += lead - q(i, batch.discrete[i]);
  }
  CHECK(loss.compute(online, target, batch, settings).bc == Approx(expected / n));
  for (int i = 0; i < n; ++i) {  // each row's own best action, shown: it may still trail by less than the margin
    Eigen::Index best = 0;
    q.row(i).maxCoeff(&best);
    batch.discrete[i] = static_cast<int>(best);
  }
  settings.bc_margin = 0.0f;
  CHECK(loss.compute(online, target, batch, settings).bc == Approx(0.0).margin(1e-7));
}

TEST_CASE("the TC-DQN loss is L_TD plus lambda times L_TC as docs/ALGORITHMS.md defines them",
          "[agents]") {
  nn::Rng rng(3);
  const int n = 4;
  nn::Mlp online(smooth(2, 2), 2 * n, rng);
  nn::Mlp target(smooth(2, 2), n, rng);
  const ReplayBatch batch = random_batch(n, 2, 2, 0, rng);
  agents::DqnLoss loss(n, 2);
  const auto terms = loss.compute(online, target, batch, {0.9f, nn::LossKind::mse, 1.0f, false, 1.0f});
  const nn::Matrix q = online.forward(batch.states);
  const nn::Matrix qt = target.forward(batch.next_obs());
  double td = 0, tc = 0;
  for (int i = 0; i < n; ++i) {
    Eigen::Index a_star;
    qt.row(i).maxCoeff(&a_star);
    const double y = batch.reward[i] + 0.9 * batch.not_terminal[i] * qt(i, a_star);
    td += std::pow(q(i, batch.discrete[i]) - y, 2) / n;
    tc += 0.5 * std::pow(q(n + i, a_star) - qt(i, a_star), 2) / n;
  }
  CHECK(terms.td == Approx(td).epsilon(1e-5));
  CHECK(terms.tc == Approx(tc).epsilon(1e-5));
}

TEST_CASE("the TC term vanishes when the target equals the online net", "[agents]") {
  nn::Rng rng(4);
  nn::Mlp online(smooth(2, 2), 8, rng);
  nn::Mlp target(smooth(2, 2), 4, rng);
  target.copy_weights_from(online);
  const ReplayBatch batch = random_batch(4, 2, 2, 0, rng);
  agents::DqnLoss loss(4, 2);
  // Zero up to rounding: the stacked 8-row pass and the 4-row pass may take different kernels.
  CHECK(loss.compute(online, target, batch, {0.9f, nn::LossKind::huber, 1.0f, false, 1.0f}).tc <= 1e-12f);
}

TEST_CASE("the DDPG critic loss gradient matches finite differences", "[agents][gradient]") {
  for (std::optional<float> tc_weight : {std::optional<float>(), std::optional<float>(0.8f)}) {
    nn::Rng rng(31);
    const int n = 6, obs_dim = 3, action_dim = 2;
    nn::Mlp critic(smooth(obs_dim + action_dim, 1), 2 * n, rng);
    nn::Mlp target_critic(smooth(obs_dim + action_dim, 1), n, rng);
    const ReplayBatch batch = random_batch(n, obs_dim, 0, action_dim, rng);
    const nn::Matrix target_action = testing::random_matrix(n, action_dim, rng);
    agents::DdpgLoss loss(n, obs_dim, action_dim);
    check_all(critic, [&] {
      const auto t = loss.critic(critic, target_critic, batch, target_action, 0.95f, tc_weight);
      return double(t.td) + tc_weight.value_or(0.0f) * t.tc;
    });
  }
}

TEST_CASE("clipped double-Q: the DDPG critics' target takes the smaller of two target critics", "[agents]") {
  nn::Rng rng(37);
  const int n = 8, obs_dim = 3, action_dim = 2;
  nn::Mlp critic(smooth(obs_dim + action_dim, 1), 2 * n, rng);
  nn::Mlp target_critic(smooth(obs_dim + action_dim, 1), n, rng);
  nn::Mlp twin(smooth(obs_dim + action_dim, 1), 2 * n, rng);
  nn::Mlp twin_target(smooth(obs_dim + action_dim, 1), n, rng);
  const ReplayBatch batch = random_batch(n, obs_dim, 0, action_dim, rng);
  const nn::Matrix target_action = testing::random_matrix(n, action_dim, rng);
  nn::Matrix now_input(n, obs_dim + action_dim), next_input(n, obs_dim + action_dim);
  now_input << batch.obs(), batch.continuous;
  next_input << batch.next_obs(), target_action;
  const nn::Matrix q1 = target_critic.forward(next_input), q2 = twin_target.forward(next_input);
  int twin_smaller = 0;
  for (int i = 0; i < n; ++i) twin_smaller += q2(i, 0) < q1(i, 0);
  REQUIRE(twin_smaller > 0);
  REQUIRE(twin_smaller < n);  // the minimum picks from both nets in this batch
  // The TD loss of a critic on the smaller target, and its TC term against its own target only.
  auto expected = [&](nn::Mlp& net, const nn::Matrix& own_target) {
    const nn::Matrix q = net.forward(now_input), q_next = net.forward(next_input);
    double td = 0.0, tc = 0.0;
    for (int i = 0; i < n; ++i) {
      const double y = batch.reward[i] + 0.9 * batch.not_terminal[i] * std::min(q1(i, 0), q2(i, 0));
      td += std::pow(q(i, 0) - y, 2) / n;
      tc += 0.5 * std::pow(q_next(i, 0) - own_target(i, 0), 2) / n;
    }
    return std::pair{td, tc};
  };
  const auto [td1, tc1] = expected(critic, q1);
  const auto [td2, tc2] = expected(twin, q2);
  agents::DdpgLoss loss(n, obs_dim, action_dim);
  const auto [terms, twin_terms] =
      loss.twin_critics(critic, target_critic, twin, twin_target, batch, target_action, 0.9f, 1.0f);
  CHECK(terms.td == Approx(td1).epsilon(1e-5));
  CHECK(terms.tc == Approx(tc1).epsilon(1e-5));
  CHECK(twin_terms.td == Approx(td2).epsilon(1e-5));
  CHECK(twin_terms.tc == Approx(tc2).epsilon(1e-5));
  check_all(critic, [&] {
    const auto t = loss.twin_critics(critic, target_critic, twin, twin_target, batch, target_action, 0.9f, 0.5f).first;
    return double(t.td) + 0.5 * t.tc;
  });
  check_all(twin, [&] {
    const auto t = loss.twin_critics(critic, target_critic, twin, twin_target, batch, target_action, 0.9f, 0.5f).second;
    return double(t.td) + 0.5 * t.tc;
  });
}

TEST_CASE("the DDPG actor gradient matches finite differences of -mean Q(s, mu(s))",
          "[agents][gradient]") {
  nn::Rng rng(41);
  const int n = 6, obs_dim = 3, action_dim = 2;
  nn::Mlp actor(smooth(obs_dim, action_dim, nn::Activation::tanh), n, rng);
  nn::Mlp critic(smooth(obs_dim + action_dim, 1), 2 * n, rng);
  const ReplayBatch batch = random_batch(n, obs_dim, 0, action_dim, rng);
  const agents::ActionBox box(agents::ActionSpace::box({-2.0f, 0.0f}, {2.0f, 1.0f}));
  agents::DdpgLoss loss(n, obs_dim, action_dim);
  for (auto* p : critic.parameters()) p->grad.setConstant(3.0f);
  check_all(actor, [&] { return double(loss.actor(actor, critic, batch, box)); });
  for (auto* p : critic.parameters()) CHECK((p->grad.array() == 3.0f).all());
}

TEST_CASE("TD3+BC's cloning term matches finite differences, and pulls the actor to the replay's actions",
          "[agents][gradient]") {
  nn::Rng rng(43);
  const int n = 6, obs_dim = 3, action_dim = 2;
  nn::Mlp actor(smooth(obs_dim, action_dim, nn::Activation::tanh), n, rng);
  nn::Mlp critic(smooth(obs_dim + action_dim, 1), 2 * n, rng);
  const ReplayBatch batch = random_batch(n, obs_dim, 0, action_dim, rng);
  const agents::ActionBox box(agents::ActionSpace::box({-2.0f, 0.0f}, {2.0f, 1.0f}));
  agents::DdpgLoss loss(n, obs_dim, action_dim);
  // A critic that values every action at 1: its normaliser holds still, and only the
  // cloning term moves the actor.
  for (auto* p : critic.parameters()) p->value.setZero();
  critic.parameters().back()->value.setConstant(1.0f);
  check_all(actor, [&] { return double(loss.actor(actor, critic, batch, box, 0.8f)) + 1.0; });
  nn::Matrix unit = batch.continuous;  // the replay's actions in half-ranges
  unit.rowwise() -= box.center;
  unit.array().rowwise() /= box.half_range.array();
  const nn::Matrix u = actor.forward(batch.obs());
  CHECK(double(loss.actor(actor, critic, batch, box, 0.8f)) == Approx(-1.0 + 0.8 * (u - unit).squaredNorm() / n));
}
