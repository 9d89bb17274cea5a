// The linear plant model: recursive least squares recovers a plant in its class, its
// one-step error is measured before it learns, forgetting follows a plant that changes,
// order 3 holds triples and cubes, a batch predicts what single predictions do, and its
// state round-trips.
#include <catch2/catch.hpp>

#include <random>
#include <sstream>

#include "agents/plant_model.h"
#include "agents/state_formats.h"

using namespace tcrl;

namespace {

// A plant in the model's class: a set-point (3 choices) and a valve whose effect scales
// with the temperature, driven by an exogenous load; the reward is linear in the features too.
struct BilinearPlant {
  double gain = 0.3;  // how strongly the valve cools per degree
  std::vector<float> step(const std::vector<float>& s, const agents::Action& a, float& reward) const {
    const double setpoint = 0.5 * a.discrete - 0.5;
    const double valve = a.continuous[0];
    const double t = s[0], load = s[1];
    const double next_t = t + 0.2 * load - gain * valve * t + 0.1 * valve * setpoint + 0.05 * setpoint;
    reward = static_cast<float>(-0.4 * valve - 0.2 * valve * t + 0.1 * a.discrete * 0.5 - 0.3 * load * valve);
    return {static_cast<float>(next_t), static_cast<float>(0.8 * load)};
  }
};

struct Sample {
  std::vector<float> obs;
  agents::Action action;
};

Sample draw(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> choice(0, 2);
  return {{u(rng), u(rng)}, {choice(rng), {u(rng)}}};
}

const agents::ActionSpace kSpace{3, {-1.0f}, {1.0f}};

// Largest error of model against plant over fresh samples, next observation and reward.
double worst_error(const agents::LinearPlantModel& model, const BilinearPlant& plant, std::mt19937_64& rng) {
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    const Sample x = draw(rng);
    float reward = 0;
    const auto next = plant.step(x.obs, x.action, reward);
    const auto p = model.predict(x.obs, x.action);
    for (int j = 0; j < 2; ++j) worst = std::max(worst, double(std::abs(p.next_obs[j] - next[j])));
    worst = std::max(worst, double(std::abs(p.reward - reward)));
  }
  return worst;
}

}  // namespace

TEST_CASE("the linear plant model recovers a plant in its class, measuring its error before it learns",
          "[agents][plant_model]") {
  agents::LinearPlantModel model(2, kSpace);
  const BilinearPlant plant;
  std::mt19937_64 rng(3);
  for (int t = 0; t < 400; ++t) {
    const Sample x = draw(rng);
    float reward = 0;
    const auto next = plant.step(x.obs, x.action, reward);
    model.learn(x.obs, x.action, reward, next);
    if (t == 4) {
      // After 5 transitions of 22 coefficients the model cannot know the plant yet.
      CHECK(model.one_step_rmse()[0] > 0.01);
    }
  }
  CHECK(model.transitions() == 400);
  CHECK(worst_error(model, plant, rng) < 1e-4);
  // The prequential error counts the early misses: well above the final fit, but finite.
  const auto rmse = model.one_step_rmse();
  REQUIRE(rmse.size() == 3);
  CHECK(rmse[0] > 1e-3);
  CHECK(std::isfinite(rmse[0]));
}

TEST_CASE("with forgetting the plant model follows a plant that changes; without it the old plant lingers",
          "[agents][plant_model]") {
  agents::LinearPlantModel remembering(2, kSpace, 1.0), forgetting(2, kSpace, 0.97);
  BilinearPlant plant;
  std::mt19937_64 rng(5);
  for (int t = 0; t < 1200; ++t) {
    if (t == 600) plant.gain = 0.1;  // the valve fouls: a third of its effect is left
    const Sample x = draw(rng);
    float reward = 0;
    const auto next = plant.step(x.obs, x.action, reward);
    remembering.learn(x.obs, x.action, reward, next);
    forgetting.learn(x.obs, x.action, reward, next);
  }
  CHECK(worst_error(forgetting, plant, rng) < 1e-3);
  CHECK(worst_error(remembering, plant, rng) > 0.02);
}

TEST_CASE("the plant model's state round-trips, refuses another shape, and its settings are checked",
          "[agents][plant_model]") {
  agents::LinearPlantModel model(2, kSpace, 0.99);
  const BilinearPlant plant;
  std::mt19937_64 rng(7);
  for (int t = 0; t < 50; ++t) {
    const Sample x = draw(rng);
    float reward = 0;
    model.learn(x.obs, x.action, reward, plant.step(x.obs, x.action, reward));
  }
  std::ostringstream saved;
  nn::StateWriter writer(saved);
  model.save_state(writer);

  agents::LinearPlantModel restored(2, kSpace, 0.99);
  std::istringstream in(saved.str());
  nn::StateReader reader(in);
  restored.load_state(reader);
  CHECK(restored.transitions() == 50);
  CHECK(restored.one_step_rmse() == model.one_step_rmse());
  const Sample probe = draw(rng);
  CHECK(restored.predict(probe.obs, probe.action).next_obs == model.predict(probe.obs, probe.action).next_obs);

  agents::LinearPlantModel other(3, kSpace);
  std::istringstream again(saved.str());
  nn::StateReader other_reader(again);
  CHECK_THROWS_AS(other.load_state(other_reader), std::runtime_error);

  CHECK_THROWS_AS(agents::LinearPlantModel(2, kSpace, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(agents::LinearPlantModel(2, kSpace, 1.5), std::invalid_argument);
  CHECK_THROWS_AS(agents::LinearPlantModel(2, kSpace, 1.0, -1.0), std::invalid_argument);
  CHECK_THROWS_AS(model.predict(std::vector<float>{0.0f}, probe.action), std::invalid_argument);
  CHECK_THROWS_AS(model.predict(probe.obs, agents::Action{3, {0.0f}}), std::invalid_argument);
}

namespace {

// Teaches each model a reward of the features over `transitions` random samples, and
// returns each one's worst reward error over 100 fresh ones.
template <class RewardOf>
std::vector<double> worst_reward_errors(std::vector<agents::LinearPlantModel*> models, RewardOf reward_of,
                                        int transitions, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (int t = 0; t < transitions; ++t) {
    const Sample x = draw(rng);
    for (auto* model : models) model->learn(x.obs, x.action, reward_of(x), x.obs);
  }
  std::vector<double> worst(models.size(), 0.0);
  for (int i = 0; i < 100; ++i) {
    const Sample x = draw(rng);
    for (std::size_t m = 0; m < models.size(); ++m) {
      worst[m] = std::max(worst[m], double(std::abs(models[m]->predict(x.obs, x.action).reward - reward_of(x))));
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("tariff features put a price times an energy in the plant model's class", "[agents][plant_model]") {
  // The reward is the second component (a price) times the valve times the first (an energy's driver).
  auto reward_of = [](const Sample& x) { return static_cast<float>(-x.obs[1] * x.action.continuous[0] * x.obs[0]); };
  agents::LinearPlantModel plain(2, kSpace), priced(2, kSpace, 1.0, 1e4, {1});
  CHECK(agents::PlantFeatures(2, kSpace, {1}).size() == 2 * agents::PlantFeatures(2, kSpace).size());
  const auto worst = worst_reward_errors({&plain, &priced}, reward_of, 600, 11);
  CHECK(worst[1] < 1e-4);
  CHECK(worst[0] > 0.05);
  CHECK_THROWS_AS(agents::PlantFeatures(2, kSpace, {2}), std::invalid_argument);
}

TEST_CASE("order 3 puts a triple of observation, action and choice, and a cube law, in the class", "[agents][plant_model]") {
  // A cooling power (valve times temperature) priced per choice, plus a pump's cube law, times a price.
  auto reward_of = [](const Sample& x) {
    const double u = x.action.continuous[0];
    return static_cast<float>(-x.obs[1] * (x.obs[0] * u * (1.0 + 0.5 * x.action.discrete) + 0.3 * u * u * u));
  };
  agents::LinearPlantModel pairs(2, kSpace, 1.0, 1e4, {1}, 2), triples(2, kSpace, 1.0, 1e4, {1}, 3);
  CHECK(agents::PlantFeatures(2, kSpace, {}, 3).size() == agents::PlantFeatures(2, kSpace).size() + 2 + 2 * 3);
  CHECK(agents::PlantFeatures::count(2, kSpace, 1, 3) == agents::PlantFeatures(2, kSpace, {1}, 3).size());
  const auto worst = worst_reward_errors({&pairs, &triples}, reward_of, 1500, 12);
  CHECK(worst[1] < 1e-4);
  CHECK(worst[0] > 0.05);
  CHECK_THROWS_AS(agents::PlantFeatures(2, kSpace, {}, 4), std::invalid_argument);
  CHECK_THROWS_AS(agents::LinearPlantModel(2, kSpace, 1.0, 1e4, {}, 1), std::invalid_argument);
}

TEST_CASE("a batch predicts what single predictions do, each row with its choice's features, a common price folded",
          "[agents][plant_model]") {
  agents::LinearPlantModel model(2, kSpace, 1.0, 1e4, {1}, 3);
  const BilinearPlant plant;
  std::mt19937_64 rng(13);
  for (int t = 0; t < 300; ++t) {
    const Sample x = draw(rng);
    float reward = 0;
    const auto next = plant.step(x.obs, x.action, reward);
    model.learn(x.obs, x.action, reward + x.obs[1] * x.action.continuous[0], next);
  }
  for (const bool common_price : {false, true}) {
    Eigen::MatrixXd obs(12, 2);
    std::vector<agents::Action> actions;
    for (int r = 0; r < 12; ++r) {
      const Sample x = draw(rng);
      obs(r, 0) = x.obs[0];
      obs(r, 1) = common_price ? 0.25 : x.obs[1];
      actions.push_back(x.action);
    }
    Eigen::MatrixXd next;
    Eigen::VectorXd reward;
    model.predict_batch(obs, actions, next, reward);
    for (int r = 0; r < 12; ++r) {
      const std::vector<float> row = {static_cast<float>(obs(r, 0)), static_cast<float>(obs(r, 1))};
      const auto one = model.predict(row, actions[r]);
      CHECK(next(r, 0) == Approx(one.next_obs[0]).margin(1e-5));
      CHECK(next(r, 1) == Approx(one.next_obs[1]).margin(1e-5));
      CHECK(reward(r) == Approx(one.reward).margin(1e-5));
    }
  }
  // A feature is active for a choice, or it is zero.
  const agents::PlantFeatures features(2, kSpace, {1}, 3);
  Eigen::VectorXd all(features.size());
  const Sample x = draw(rng);
  features.fill(x.obs, x.action, all);
  const std::vector<int>& active = features.active(x.action.discrete);
  CHECK(static_cast<int>(active.size()) < features.size());
  for (int f = 0; f < features.size(); ++f) {
    if (std::find(active.begin(), active.end(), f) == active.end()) CHECK(all(f) == 0.0);
  }
  std::vector<agents::Action> wrong = {{3, {0.0f}}};
  Eigen::MatrixXd one_row = Eigen::MatrixXd::Zero(1, 2), next;
  Eigen::VectorXd reward;
  CHECK_THROWS_AS(model.predict_batch(one_row, wrong, next, reward), std::invalid_argument);
}

namespace {

// BilinearPlant seen through instruments of other units: its temperature in thousandths
// around 20 000 (a reading in mK), its load in thousands (W), its valve on a box of
// [0, 8000]. The same plant; only the numbers differ.
struct Instrumented {
  static constexpr double kTemperatureScale = 1000.0, kTemperatureOffset = 20000.0, kLoadScale = 1000.0;
  BilinearPlant plant;
  static std::vector<float> raw(const std::vector<float>& s) {
    return {static_cast<float>(s[0] * kTemperatureScale + kTemperatureOffset), static_cast<float>(s[1] * kLoadScale)};
  }
  static agents::Action raw(const agents::Action& a) { return {a.discrete, {(a.continuous[0] + 1.0f) * 4000.0f}}; }
};

const agents::ActionSpace kWideSpace{3, {0.0f}, {8000.0f}};

}  // namespace

TEST_CASE("a normalised plant model holds its first transitions, then fits signals of any units as well as unit ones",
          "[agents][plant_model]") {
  constexpr int kAfter = 24;
  agents::LinearPlantModel unit(2, kSpace, 1.0, 1e4, {}, 3, kAfter);
  agents::LinearPlantModel wide(2, kWideSpace, 1.0, 1e4, {}, 3, kAfter);
  agents::LinearPlantModel unnormalised(2, kWideSpace, 1.0, 1e4, {}, 3, 0);
  const BilinearPlant plant;
  std::mt19937_64 rng(11);
  for (int t = 0; t < 400; ++t) {
    const Sample x = draw(rng);
    float reward = 0;
    const auto next = plant.step(x.obs, x.action, reward);
    unit.learn(x.obs, x.action, reward, next);
    wide.learn(Instrumented::raw(x.obs), Instrumented::raw(x.action), reward, Instrumented::raw(next));
    unnormalised.learn(Instrumented::raw(x.obs), Instrumented::raw(x.action), reward, Instrumented::raw(next));
    if (t == kAfter - 2) {
      // Held until the normalisation is decided: nothing learned, every prediction "no change".
      CHECK(wide.held() == static_cast<std::size_t>(kAfter - 1));
      CHECK(wide.transitions() == 0);
      CHECK(wide.predict(Instrumented::raw(x.obs), Instrumented::raw(x.action)).next_obs == Instrumented::raw(x.obs));
    }
    if (t == kAfter - 1) {
      CHECK(wide.held() == 0);
      CHECK(wide.transitions() == kAfter);
    }
  }
  // The temperature's normalisation follows what was seen, around 20 000 mK.
  CHECK(wide.normalization().obs_offset[0] == Approx(Instrumented::kTemperatureOffset).margin(1000.0));
  CHECK(wide.normalization().action_offset[0] == Approx(4000.0));
  // Predictions in the wide units, brought back to the unit ones, are as good as the unit model's.
  double worst_wide = 0, worst_raw = 0;
  for (int i = 0; i < 200; ++i) {
    const Sample x = draw(rng);
    float reward = 0;
    const auto next = plant.step(x.obs, x.action, reward);
    const auto wide_p = wide.predict(Instrumented::raw(x.obs), Instrumented::raw(x.action));
    const auto raw_p = unnormalised.predict(Instrumented::raw(x.obs), Instrumented::raw(x.action));
    const double t_wide = (wide_p.next_obs[0] - Instrumented::kTemperatureOffset) / Instrumented::kTemperatureScale;
    const double t_raw = (raw_p.next_obs[0] - Instrumented::kTemperatureOffset) / Instrumented::kTemperatureScale;
    worst_wide = std::max({worst_wide, std::abs(t_wide - next[0]), double(std::abs(wide_p.reward - reward))});
    worst_raw = std::max({worst_raw, std::abs(t_raw - next[0]), double(std::abs(raw_p.reward - reward))});
  }
  CHECK(worst_error(unit, plant, rng) < 1e-3);
  CHECK(worst_wide < 1e-2);  // float observations of 20 000 keep about 1e-3 of a unit
  // Without normalisation the same data fits far worse: the prior swamps the small features.
  CHECK(worst_raw > 10 * worst_wide);
}

TEST_CASE("a plant model's held transitions and normalisation round-trip; an older state keeps the identity",
          "[agents][plant_model]") {
  agents::LinearPlantModel model(2, kWideSpace, 1.0, 1e4, {}, 2, 10);
  const BilinearPlant plant;
  std::mt19937_64 rng(13);
  auto learn = [&](agents::LinearPlantModel& m, int n, std::mt19937_64& r) {
    for (int t = 0; t < n; ++t) {
      const Sample x = draw(r);
      float reward = 0;
      const auto next = plant.step(x.obs, x.action, reward);
      m.learn(Instrumented::raw(x.obs), Instrumented::raw(x.action), reward, Instrumented::raw(next));
    }
  };
  learn(model, 6, rng);
  std::ostringstream saved;
  nn::StateWriter writer(saved);
  model.save_state(writer);
  agents::LinearPlantModel restored(2, kWideSpace, 1.0, 1e4, {}, 2, 10);
  std::istringstream in(saved.str());
  nn::StateReader reader(in);
  restored.load_state(reader);
  CHECK(restored.held() == 6);
  // Both go on alike: the held ones are learned with the rest at the tenth.
  std::mt19937_64 rng_a(17), rng_b(17);
  learn(model, 20, rng_a);
  learn(restored, 20, rng_b);
  CHECK(restored.transitions() == 26);
  CHECK(restored.normalization().obs_offset == model.normalization().obs_offset);
  const Sample probe = draw(rng);
  CHECK(restored.predict(Instrumented::raw(probe.obs), Instrumented::raw(probe.action)).next_obs ==
        model.predict(Instrumented::raw(probe.obs), Instrumented::raw(probe.action)).next_obs);

  // A state written before normalisation existed (format 8): the model keeps what it learned with.
  agents::LinearPlantModel legacy_writer(2, kWideSpace);
  std::ostringstream old;
  nn::StateWriter old_writer(old);
  legacy_writer.save_state(old_writer);
  std::string bytes = old.str();
  const std::size_t normalization_bytes = 4 * 8 + 8 * (2 + 2 + 1 + 1) + 8;  // four lengths, six values, held count
  bytes.resize(bytes.size() - normalization_bytes);
  agents::LinearPlantModel legacy(2, kWideSpace, 1.0, 1e4, {}, 2, 10);
  std::istringstream old_in(bytes);
  nn::StateReader old_reader(old_in, agents::kFormatKeptPolicy);
  legacy.load_state(old_reader);
  CHECK(legacy.normalization().action_offset == std::vector<double>{0.0});
  CHECK(legacy.normalization().obs_inverse_scale == std::vector<double>{1.0, 1.0});
}

TEST_CASE("a normalised model's batch predicts what its single predictions do, a common price folded too",
          "[agents][plant_model]") {
  agents::LinearPlantModel model(2, kWideSpace, 1.0, 1e4, {1}, 3, 24);
  const BilinearPlant plant;
  std::mt19937_64 rng(19);
  for (int t = 0; t < 300; ++t) {
    const Sample x = draw(rng);
    float reward = 0;
    const auto next = plant.step(x.obs, x.action, reward);
    model.learn(Instrumented::raw(x.obs), Instrumented::raw(x.action), reward + x.obs[1] * x.action.continuous[0],
                Instrumented::raw(next));
  }
  REQUIRE(model.normalization().obs_inverse_scale[1] != 1.0);
  for (const bool common_price : {false, true}) {
    Eigen::MatrixXd obs(12, 2);
    std::vector<agents::Action> actions;
    for (int r = 0; r < 12; ++r) {
      const Sample x = draw(rng);
      const auto raw = Instrumented::raw(x.obs);
      obs(r, 0) = raw[0];
      obs(r, 1) = common_price ? 250.0 : raw[1];
      actions.push_back(Instrumented::raw(x.action));
    }
    Eigen::MatrixXd next;
    Eigen::VectorXd reward;
    model.predict_batch(obs, actions, next, reward);
    for (int r = 0; r < 12; ++r) {
      const std::vector<float> row = {static_cast<float>(obs(r, 0)), static_cast<float>(obs(r, 1))};
      const auto one = model.predict(row, actions[r]);
      CHECK(next(r, 0) == Approx(one.next_obs[0]).margin(1e-2));  // float rows of 20 000
      CHECK(next(r, 1) == Approx(one.next_obs[1]).margin(1e-3));
      CHECK(reward(r) == Approx(one.reward).margin(1e-4));
    }
  }
}
