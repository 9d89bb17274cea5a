// The mpc model's error over a plan's horizon: near zero for a model of the plant's own
// class, far larger for one that learned nothing, measured once per full window
// and never across an episode's end.
#include <catch2/catch.hpp>

#include "agents/model_horizon_error.h"

using namespace tcrl;

namespace {

const agents::ActionSpace kSpace = agents::ActionSpace::box({0.0f}, {1.0f});

// obs = [charge, price]: the charge decays by 20 % a step and u adds to it; the reward is
// -price * u. The price (exogenous) alternates.
struct Storage {
  float charge = 2.0f, price = 1.0f;
  float step(float u, int t) {
    charge = 0.8f * charge + u;
    const float reward = -price * u;
    price = t % 2 == 0 ? 3.0f : 1.0f;
    return reward;
  }
};

// Feeds `steps` transitions of u = (t % 5) / 5 to error (and, when learning, to model),
// the last ending its episode.
void feed(agents::ModelHorizonError& error, agents::LinearPlantModel& model, int steps, bool learning) {
  Storage plant;
  for (int t = 0; t < steps; ++t) {
    const std::vector<float> obs = {plant.charge, plant.price};
    const agents::Action a{-1, {static_cast<float>(t % 5) / 5.0f}};
    const float reward = plant.step(a.continuous[0], t);
    const std::vector<float> next = {plant.charge, plant.price};
    error.record(model, obs, a, reward, next, t + 1 == steps);
    if (learning) model.learn(obs, a, reward, next);
  }
}

}  // namespace

TEST_CASE("a model of the plant's class drifts nowhere over the horizon; one that learned nothing does",
          "[agents][mpc]") {
  agents::LinearPlantModel learned(2, kSpace), blank(2, kSpace);
  agents::ModelHorizonError good(2, 8, {1}), bad(2, 8, {1});
  feed(good, learned, 200, true);
  feed(bad, blank, 200, false);
  REQUIRE(good.rmse().size() == 3);  // the charge, the price, the reward's sum
  CHECK(good.rmse()[0] < 1e-3);
  CHECK(good.rmse()[1] == 0.0);  // exogenous: taken from what happened
  CHECK(good.rmse()[2] < 1e-3);
  // The blank model predicts no change: its last charge is the window's first, where the
  // plant's moved with the actions, and it predicts no cost.
  CHECK(bad.rmse()[0] > 0.1);
  CHECK(bad.rmse()[0] > 1000 * good.rmse()[0]);
  CHECK(bad.rmse()[2] > 0.5);
}

TEST_CASE("the horizon error measures each full window of an episode, none across its end", "[agents][mpc]") {
  agents::LinearPlantModel model(2, kSpace);
  agents::ModelHorizonError error(2, 4, {1});
  CHECK(error.rmse().empty());
  feed(error, model, 6, true);  // windows end at transitions 4, 5 and 6
  CHECK(error.windows() == 3);
  feed(error, model, 3, true);  // an episode shorter than the horizon
  CHECK(error.windows() == 3);
  feed(error, model, 4, true);
  CHECK(error.windows() == 4);
  CHECK(error.horizon() == 4);
  error.restart();  // as a restored session's does
  CHECK(error.windows() == 0);
  CHECK(error.rmse().empty());
  feed(error, model, 4, true);
  CHECK(error.windows() == 1);
  CHECK_THROWS_AS(agents::ModelHorizonError(2, 0, {}), std::invalid_argument);
  CHECK_THROWS_AS(agents::ModelHorizonError(2, 4, {2}), std::invalid_argument);
}
