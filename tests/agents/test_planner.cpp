// The CEM planner on small models whose best plans are known: it steers a continuous
// state, picks the rewarding discrete choice, acts on the forecast it is given, never
// returns less (by the model) than a candidate, its refining sweeps find what a weak
// sampling misses, and it refuses requests of the wrong shape.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "agents/planner.h"

using namespace tcrl;

namespace {

// obs = [position, price]; the action moves the position by half its value; the reward is
// -position'^2 - price * |action| - (choice == 2 ? 0 : 0.5).
class ToyModel final : public agents::PlanningModel {
 public:
  int obs_dim() const override { return 2; }
  void predict_batch(const Eigen::MatrixXd& obs, const std::vector<agents::Action>& actions, Eigen::MatrixXd& next,
                     Eigen::VectorXd& reward) const override {
    next = obs;
    reward.resize(obs.rows());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const agents::Action& a = actions[static_cast<std::size_t>(i)];
      next(i, 0) = obs(i, 0) + 0.5 * a.continuous[0];
      reward(i) = -next(i, 0) * next(i, 0) - obs(i, 1) * std::abs(a.continuous[0]) - (a.discrete == 2 ? 0.0 : 0.5);
    }
  }
};

const agents::ActionSpace kSpace{3, {-1.0f}, {1.0f}};
const std::vector<int> kPrice = {1};

agents::PlannerSettings settings() {
  agents::PlannerSettings s;
  s.horizon = 8;
  s.samples = 128;
  s.iterations = 6;
  s.elites = 16;
  return s;
}

}  // namespace

TEST_CASE("the planner steers toward the reward, picks the rewarding choice and never does worse than a candidate",
          "[agents][planner]") {
  const ToyModel model;
  agents::CemPlanner planner(kSpace, settings(), 3);
  const std::vector<float> obs = {2.0f, 0.0f};
  const std::vector<std::vector<float>> free(7, std::vector<float>{0.0f});
  agents::PlanRequest request;
  request.obs = obs;
  request.horizon = 8;
  request.exogenous = kPrice;
  request.forecast = free;
  const std::vector<agents::Action> idle(8, agents::Action{0, {0.0f}});
  request.candidates = {idle};
  const agents::Plan plan = planner.plan(model, request);
  REQUIRE(plan.actions.size() == 8);
  CHECK(plan.actions[0].continuous[0] < -0.8f);  // from 2, full speed toward 0
  CHECK(plan.actions[0].discrete == 2);
  // Driving to 0 in 4 steps costs 2.25 + 1 + 0.25 = 3.5, the optimum; the search comes near it.
  // Idling at 2 with the wrong choice, the candidate, costs 8 x 4.5.
  CHECK(plan.value > -4.5);

  // Given the optimum as a candidate, the plan is worth at least as much.
  std::vector<agents::Action> best(8, agents::Action{2, {0.0f}});
  for (int k = 0; k < 4; ++k) best[k].continuous[0] = -1.0f;
  request.candidates.push_back(best);
  CHECK(planner.plan(model, request).value >= Approx(-3.5).margin(1e-9));
}

TEST_CASE("the planner acts on the forecast: it waits for the cheap hours the forecast gives", "[agents][planner]") {
  const ToyModel model;
  agents::CemPlanner planner(kSpace, settings(), 5);
  // Position 1 now, and moving costs 10 now and in the next 3 steps, then nothing.
  const std::vector<float> obs = {1.0f, 10.0f};
  std::vector<std::vector<float>> forecast(7, std::vector<float>{0.0f});
  for (int k = 0; k < 3; ++k) forecast[k] = {10.0f};
  agents::PlanRequest request;
  request.obs = obs;
  request.horizon = 8;
  request.exogenous = kPrice;
  request.forecast = forecast;
  const agents::Plan waits = planner.plan(model, request);
  CHECK(std::abs(waits.actions[0].continuous[0]) < 0.2f);  // moving now costs more than waiting at 1 does

  for (auto& row : forecast) row = {10.0f};  // dear all day: it still waits, moving never pays
  const agents::Plan dear = planner.plan(model, request);
  CHECK(std::abs(dear.actions[4].continuous[0]) < 0.3f);
  for (auto& row : forecast) row = {0.0f};  // cheap from the next step on: the planner moves then
  const agents::Plan cheap = planner.plan(model, request);
  CHECK(cheap.actions[1].continuous[0] < -0.6f);
}

// Each step k has its own best action: the value +0.9 or -0.7 in turn and the choice k % 3;
// the reward is minus the squared distance to the value and 1 for another choice. The
// optimum is 0; a sampling of 8 sequences over 8 steps x 2 parts comes nowhere near it.
class TargetsModel final : public agents::PlanningModel {
 public:
  int obs_dim() const override { return 1; }  // the step
  void predict_batch(const Eigen::MatrixXd& obs, const std::vector<agents::Action>& actions, Eigen::MatrixXd& next,
                     Eigen::VectorXd& reward) const override {
    next = obs.array() + 1.0;
    reward.resize(obs.rows());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const agents::Action& a = actions[static_cast<std::size_t>(i)];
      const int k = static_cast<int>(obs(i, 0));
      const double target = k % 2 == 0 ? 0.9 : -0.7;
      reward(i) = -std::pow(a.continuous[0] - target, 2) - (a.discrete == k % 3 ? 0.0 : 1.0);
    }
  }
};

TEST_CASE("refining sweeps find each block's best action where a weak sampling does not", "[agents][planner]") {
  agents::PlannerSettings weak = settings();
  weak.samples = 8;
  weak.elites = 2;
  weak.iterations = 1;
  agents::PlannerSettings refined = weak;
  refined.refine_sweeps = 8;
  const TargetsModel model;
  const std::vector<float> obs = {0.0f};
  agents::PlanRequest request;
  request.obs = obs;
  request.horizon = 8;
  agents::CemPlanner sampling(kSpace, weak, 9), refining(kSpace, refined, 9);
  const agents::Plan sampled = sampling.plan(model, request);
  const agents::Plan plan = refining.plan(model, request);
  CHECK(sampled.value < -2.0);
  CHECK(plan.value > -0.01);  // within 0.035 of each value, every choice right
  for (int k = 0; k < 8; ++k) {
    CHECK(plan.actions[k].discrete == k % 3);
    CHECK(plan.actions[k].continuous[0] == Approx(k % 2 == 0 ? 0.9 : -0.7).margin(0.035));
  }
  // The sweeps start from the sampling's best (the same seed draws the same samples).
  CHECK(plan.value >= sampled.value);
  // How many sequences a sweep rolls out at most: 8 blocks of 2 other choices, 4 moves of
  // the value and each of them with a move of the value (2 x 2).
  CHECK(agents::CemPlanner::max_sequences(kSpace, refined) == 8 * (2 + 4 + 4));
  CHECK(agents::CemPlanner::max_sequences(kSpace, weak) == 8);
  agents::PlannerSettings bad = refined;
  bad.refine_sweeps = -1;
  CHECK_THROWS_AS(agents::CemPlanner(kSpace, bad, 1), std::invalid_argument);
}

TEST_CASE("the planner refuses settings and requests of the wrong shape", "[agents][planner]") {
  const ToyModel model;
  agents::PlannerSettings bad = settings();
  bad.elites = bad.samples + 1;
  CHECK_THROWS_AS(agents::CemPlanner(kSpace, bad, 1), std::invalid_argument);
  bad = settings();
  bad.block = 0;
  CHECK_THROWS_AS(agents::CemPlanner(kSpace, bad, 1), std::invalid_argument);

  agents::CemPlanner planner(kSpace, settings(), 1);
  const std::vector<float> obs = {0.0f, 0.0f}, short_obs = {0.0f};
  const std::vector<std::vector<float>> forecast(7, std::vector<float>{0.0f});
  const std::vector<std::vector<float>> short_forecast(3, std::vector<float>{0.0f});
  const std::vector<std::vector<float>> wide_forecast(7, std::vector<float>{0.0f, 1.0f});
  const std::vector<int> outside = {2};
  auto request = [&] {
    agents::PlanRequest r;
    r.obs = obs;
    r.horizon = 8;
    r.exogenous = kPrice;
    r.forecast = forecast;
    return r;
  };
  CHECK_NOTHROW(planner.plan(model, request()));
  auto r = request();
  r.obs = short_obs;
  CHECK_THROWS_WITH(planner.plan(model, r), Catch::Contains("expected 2"));
  r = request();
  r.horizon = 9;
  CHECK_THROWS_WITH(planner.plan(model, r), Catch::Contains("1 to 8 steps"));
  r = request();
  r.forecast = short_forecast;
  CHECK_THROWS_WITH(planner.plan(model, r), Catch::Contains("the plan needs 7"));
  r = request();
  r.forecast = wide_forecast;
  CHECK_THROWS_WITH(planner.plan(model, r), Catch::Contains("one value per component"));
  r = request();
  r.exogenous = outside;
  CHECK_THROWS_WITH(planner.plan(model, r), Catch::Contains("out of range"));
}

// A model that overflows: every rollout's return is NaN or inf.
class DivergingModel final : public agents::PlanningModel {
 public:
  int obs_dim() const override { return 2; }
  void predict_batch(const Eigen::MatrixXd& obs, const std::vector<agents::Action>& actions, Eigen::MatrixXd& next,
                     Eigen::VectorXd& reward) const override {
    next = obs * 1e200;
    reward = Eigen::VectorXd::Constant(obs.rows(), std::numeric_limits<double>::quiet_NaN());
    (void)actions;
  }
};

TEST_CASE("a model whose rollouts overflow still gets a plan of the horizon's length", "[agents][planner]") {
  agents::PlannerSettings refining = settings();
  refining.refine_sweeps = 3;  // which find nothing finite either
  refining.value_states = 16;  // nor does the value plan: its fit has no finite state
  agents::CemPlanner planner(kSpace, refining, 3);
  const DivergingModel model;
  const std::vector<float> obs = {1.0f, 1.0f};
  agents::PlanRequest request;
  request.obs = obs;
  request.horizon = 8;
  const agents::Plan plan = planner.plan(model, request);
  REQUIRE(plan.actions.size() == 8);
  CHECK(plan.value == -std::numeric_limits<double>::infinity());
  CHECK(plan.actions.front().continuous.size() == 1);
}

// A store: obs = [charge, price, step]; the action (0 to 1) charges that much at the price,
// and at the last step the charge's distance d from 4 costs 2 d^2. The price is 1 for the
// first six steps and 3 for the last six (the forecast gives price and step). The optimum
// charges 3.75 in the cheap steps (-3.875); a unit in a dear step costs 2 more.
class StoreModel final : public agents::PlanningModel {
 public:
  static constexpr int kHorizon = 12;
  int obs_dim() const override { return 3; }
  void predict_batch(const Eigen::MatrixXd& obs, const std::vector<agents::Action>& actions, Eigen::MatrixXd& next,
                     Eigen::VectorXd& reward) const override {
    next = obs;
    reward.resize(obs.rows());
    for (Eigen::Index i = 0; i < obs.rows(); ++i) {
      const double charge = actions[static_cast<std::size_t>(i)].continuous[0];
      next(i, 0) = obs(i, 0) + charge;
      reward(i) = -obs(i, 1) * charge;
      if (obs(i, 2) == kHorizon - 1) reward(i) -= 2.0 * std::pow(next(i, 0) - 4.0, 2);
    }
  }
};

TEST_CASE("the fitted-value plan finds a store's cheap hours where sampled sequences do not", "[agents][planner]") {
  const agents::ActionSpace space{0, {0.0f}, {1.0f}};
  agents::PlannerSettings weak;
  weak.horizon = StoreModel::kHorizon;
  weak.samples = 32;
  weak.elites = 4;
  weak.iterations = 2;
  agents::PlannerSettings valued = weak;
  valued.value_states = 32;
  const StoreModel model;
  const std::vector<float> obs = {0.0f, 1.0f, 0.0f};
  std::vector<std::vector<float>> forecast;
  for (int k = 1; k < StoreModel::kHorizon; ++k) forecast.push_back({k < 6 ? 1.0f : 3.0f, float(k)});
  const std::vector<int> exogenous = {1, 2};
  agents::PlanRequest request;
  request.obs = obs;
  request.horizon = StoreModel::kHorizon;
  request.exogenous = exogenous;
  request.forecast = forecast;
  agents::CemPlanner sampling(space, weak, 4), with_value(space, valued, 4);
  const agents::Plan sampled = sampling.plan(model, request);
  const agents::Plan plan = with_value.plan(model, request);
  CHECK(sampled.value < -5.0);
  // The grid's halves reach 3.5 or 4 (-4), 0.125 from the optimum.
  CHECK(plan.value >= Approx(-4.0).margin(1e-6));
  double cheap = 0, dear = 0;
  for (int k = 0; k < StoreModel::kHorizon; ++k) (k < 6 ? cheap : dear) += plan.actions[k].continuous[0];
  CHECK(cheap >= 3.5);
  CHECK(cheap <= 4.0);
  CHECK(dear == 0.0);
  // Its batch: 32 states times the grid's 3 values; more than the samples a sweep-less
  // planner otherwise rolls out at once.
  CHECK(agents::CemPlanner::max_sequences(space, valued) == 96);
  valued.value_states = valued.samples + 1;
  CHECK_THROWS_AS(agents::CemPlanner(space, valued, 1), std::invalid_argument);
  valued.value_states = 8;
  valued.value_levels = 1;
  CHECK_THROWS_AS(agents::CemPlanner(space, valued, 1), std::invalid_argument);
}
