// The mpc agent on a storage plant whose best actions are known: it identifies the plant
// from its random first steps, then plans to keep the charge in its band at the least cost,
// charges ahead of a price rise its forecast shows, comes back from a checkpoint acting the
// same, and refuses configs and requests it cannot honour.
#include <catch2/catch.hpp>

#include <random>
#include <sstream>

#include "agents/agent_factory.h"
#include "agents/mpc_agent.h"
#include "agents/planning_policy.h"

using namespace tcrl;
using Catch::Matchers::Contains;

namespace {

// obs = [charge, price]. The charge decays by 20 % a step and the action u in [0, 1] adds
// to it; the reward is -price * u, and 5 per unit of charge outside [1, 3].
struct Storage {
  double charge = 2.0, price = 1.0;
  std::vector<double> obs() const { return {charge, price}; }
  double step(double u, double next_price) {
    charge = 0.8 * charge + u;
    const double cost = price * u;
    price = next_price;
    return -cost - 5.0 * std::max({0.0, 1.0 - charge, charge - 3.0});
  }
};

const agents::ActionSpace kSpace = agents::ActionSpace::box({0.0f}, {1.0f});

agents::Settings settings() {
  return {{"learning_starts", 100.0}, {"exogenous", std::vector<double>{1.0}},
          {"comfort_bands", std::vector<double>{0.0, 1.0, 3.0, 5.0}}, {"horizon", 8.0},
          {"samples", 256.0}, {"iterations", 8.0}, {"elites", 16.0}, {"explore_probability", 0.0}};
}

std::vector<float> floats(const std::vector<double>& v) { return {v.begin(), v.end()}; }

// Runs the agent for steps steps on the storage plant with prices drawn from {1, 3}.
void identify(agents::MpcAgent& agent, agents::Policy& policy, int steps) {
  Storage plant;
  std::mt19937 prices(4);
  agents::ActorSlot stream;
  for (int t = 0; t < steps; ++t) {
    const std::vector<double> obs = plant.obs();
    const agents::Action a = policy.act({.obs = obs, .explore = true, .env_steps = t}, stream);
    const float reward = static_cast<float>(plant.step(a.continuous[0], prices() % 2 == 0 ? 1.0 : 3.0));
    const std::vector<float> now = floats(obs), next = floats(plant.obs());
    agent.observe({now, a, reward, next, false, false});
    agent.train_due();
    agent.publish(policy);
  }
}

std::unique_ptr<agents::MpcAgent> make_mpc(agents::Settings s = settings()) {
  auto agent = agents::make_agent({"mpc", 2, kSpace, std::move(s), 7});
  return std::unique_ptr<agents::MpcAgent>(static_cast<agents::MpcAgent*>(agent.release()));
}

}  // namespace

TEST_CASE("mpc identifies a plant from its random first steps and keeps it in its band", "[agents][mpc]") {
  auto agent = make_mpc();
  auto policy = agent->make_policy(11);
  identify(*agent, *policy, 100);
  CHECK(agent->stats().gradient_steps == 100);  // one model update per transition
  REQUIRE(agent->stats().model_rmse.size() == 3);  // the charge, the price, the reward's learned part
  // The charge and the learned part of the reward (-price * u) are in the model's class.
  const auto predicted = agent->model().predict(std::vector<float>{1.5f, 3.0f}, agents::Action{-1, {0.25f}});
  CHECK(predicted.next_obs[0] == Approx(0.8 * 1.5 + 0.25).margin(1e-3));
  CHECK(predicted.reward == Approx(-3.0 * 0.25).margin(1e-3));
  // Closed loop at a flat price: in band at every step, and buying little more than the decay.
  Storage plant;
  plant.charge = 1.5;
  agents::ActorSlot stream;
  double bought = 0;
  for (int t = 0; t < 40; ++t) {
    const agents::Action a = policy->act({.obs = plant.obs(), .explore = false}, stream);
    bought += a.continuous[0];
    plant.step(a.continuous[0], 1.0);
    INFO("step " << t << ", charge " << plant.charge);
    CHECK(plant.charge > 0.97);
    CHECK(plant.charge < 3.03);
  }
  CHECK(bought / 40 < 0.25);  // holding 1 costs 0.2 a step; staying at 3 would cost 0.6
}

TEST_CASE("mpc charges ahead of a price rise its forecast shows", "[agents][mpc]") {
  auto agent = make_mpc();
  auto policy = agent->make_policy(11);
  identify(*agent, *policy, 100);
  const std::vector<double> now = {1.2, 1.0};
  const std::vector<double> flat(7, 1.0), rising(7, 4.0);
  agents::ActorSlot a, b;
  const float u_flat = policy->act({.obs = now, .ahead = flat, .explore = false}, a).continuous[0];
  const float u_rising = policy->act({.obs = now, .ahead = rising, .explore = false}, b).continuous[0];
  INFO("flat " << u_flat << ", rising " << u_rising);
  CHECK(u_flat < 0.15);  // 0.04 tops the charge up to the band
  CHECK(u_rising > 0.9);  // all it may: a unit bought now at 1 beats one at 4 later, even decayed
  CHECK(policy->forecast_shape().exogenous == std::vector<int>{1});
  CHECK(policy->forecast_shape().rows == 8);
}

TEST_CASE("mpc plans no further than the episode's end it is told of", "[agents][mpc]") {
  auto agent = make_mpc();
  auto policy = agent->make_policy(11);
  identify(*agent, *policy, 100);
  const std::vector<double> now = {1.2, 1.0};
  const std::vector<double> rising(7, 4.0);
  agents::ActorSlot a, b, c;
  // On the episode's last action, charge bought for later is never used: it tops up to the
  // band (0.04) and no more. Three actions before the end, it buys now, at 1, what keeps the
  // charge in band to the end without buying at 4: 1.5625 - 0.96, about 0.6, and no more.
  const float last = policy->act({.obs = now, .ahead = rising, .explore = false, .steps_left = 1}, a).continuous[0];
  const std::vector<double> two_rows(2, 4.0);
  const float third_last =
      policy->act({.obs = now, .ahead = two_rows, .explore = false, .steps_left = 3}, b).continuous[0];
  INFO("last " << last << ", third last " << third_last);
  CHECK(last < 0.15);
  CHECK(third_last == Approx(0.6).margin(0.1));
  // The forecast reaches the episode's end, not the horizon: two rows are short of a plan
  // of the whole horizon.
  CHECK_THROWS_AS(policy->act({.obs = now, .ahead = two_rows, .explore = false}, c), std::invalid_argument);
}

TEST_CASE("an mpc agent comes back from its checkpoint planning the same actions", "[agents][mpc]") {
  auto agent = make_mpc();
  auto policy = agent->make_policy(11);
  identify(*agent, *policy, 120);
  std::ostringstream saved, saved_rng;
  nn::StateWriter out(saved), rng_out(saved_rng);
  agent->save_state(out);
  policy->save_rng(rng_out);

  auto restored = make_mpc();
  std::istringstream in(saved.str()), rng_in(saved_rng.str());
  nn::StateReader reader(in), rng_reader(rng_in);
  restored->load_state(reader);
  auto restored_policy = restored->make_policy(99);  // another seed: the saved generators replace it
  restored_policy->load_rng(rng_reader);
  CHECK(restored->stats().env_steps == 120);
  CHECK(restored->stats().model_rmse == agent->stats().model_rmse);
  agents::ActorSlot a, b;
  for (double charge : {1.1, 2.0, 2.9}) {
    const std::vector<double> obs = {charge, 3.0};
    CHECK(policy->act({.obs = obs, .explore = true, .env_steps = 500}, a).continuous ==
          restored_policy->act({.obs = obs, .explore = true, .env_steps = 500}, b).continuous);
  }
  // A checkpoint of another shape is refused.
  auto other = agents::make_agent({"mpc", 3, kSpace, {}, 7});
  std::istringstream again(saved.str());
  nn::StateReader other_reader(again);
  CHECK_THROWS_AS(other->load_state(other_reader), std::runtime_error);
}

TEST_CASE("mpc refuses configs it cannot honour, naming the field", "[agents][mpc][config]") {
  const auto refused = [](agents::Settings s, int obs_dim = 2) {
    try {
      agents::make_agent({"mpc", obs_dim, kSpace, std::move(s), 1});
    } catch (const agents::ConfigError& e) {
      return e.field() + ": " + e.what();
    }
    return std::string("accepted");
  };
  CHECK_THAT(refused({{"comfort_bands", std::vector<double>{0, 1, 3}}}), Contains("comfort_bands") && Contains("groups of 4"));
  CHECK_THAT(refused({{"comfort_bands", std::vector<double>{0, 3, 1, 5}}}), Contains("is above high"));
  CHECK_THAT(refused({{"scheduled_comfort_bands", std::vector<double>{0, 1, 20, 23, 16, 26}}}),
             Contains("scheduled_comfort_bands") && Contains("groups of 7"));
  CHECK_THAT(refused({{"scheduled_comfort_bands", std::vector<double>{0, 1, 20, 23, 26, 16, 5}}}),
             Contains("scheduled_comfort_bands group 1") && Contains("low 26 is above high 16"));
  CHECK_THAT(refused({{"scheduled_comfort_bands", std::vector<double>{0, 1, 20, 23, 16, 26, -5}}}),
             Contains("price -5 is negative"));
  CHECK_THAT(refused({{"scheduled_comfort_bands", std::vector<double>{0, 4, 20, 23, 16, 26, 5}}}),
             Contains("scheduled_comfort_bands") && Contains("indices 0 to 1"));
  CHECK_THAT(refused({{"comfort_margin", -0.5}}), Contains("comfort_margin"));
  CHECK_THAT(refused({{"exogenous", std::vector<double>{5}}}), Contains("exogenous") && Contains("indices 0 to 1"));
  CHECK_THAT(refused({{"tariffs", std::vector<double>{0.5}}}), Contains("tariffs") && Contains("whole numbers"));
  CHECK_THAT(refused({{"elites", 200.0}}), Contains("elites") && Contains("more than samples"));
  CHECK_THAT(refused({{"block", 30.0}}), Contains("block") && Contains("longer than horizon"));
  CHECK_THAT(refused({{"value_states", 300.0}}), Contains("value_states") && Contains("more than samples"));
  CHECK_THAT(refused({{"value_levels", 1.0}}), Contains("value_levels"));
  CHECK_THAT(refused({{"obs_scaling", std::string("running")}}), Contains("obs_scaling none"));
  CHECK_THAT(refused({{"hidden", std::string("64,64")}}), Contains("hidden"));
  CHECK_THAT(refused({{"exogenous", std::vector<double>{1, 1}}}), Contains("holds index 1 twice"));
  CHECK_THAT(refused({}, 60000), Contains("obs_dim") && Contains("features"));  // refused before any allocation
  CHECK(refused({}) == "accepted");
  // Every kind of action space.
  CHECK_NOTHROW(agents::make_agent({"mpc", 2, agents::ActionSpace::discrete(3), {}, 1}));
  CHECK_NOTHROW(agents::make_agent({"mpc", 2, agents::ActionSpace{3, {0.0f}, {1.0f}}, {}, 1}));
  // No replay: offline passes are refused.
  auto agent = make_mpc();
  CHECK(agent->offline_refusal().has_value());
  CHECK_THROWS_AS(agent->owe_gradient_steps(10), agents::ConfigError);
}

TEST_CASE("mpc's search settings are live, from the next publish on; those that size its buffers are not",
          "[agents][mpc]") {
  auto agent = make_mpc();
  auto policy = agent->make_policy(11);
  auto& planning = dynamic_cast<agents::PlanningPolicy&>(*policy);
  const double low_before = planning.planned_bands().front().low;
  const agents::Settings applied =
      agent->reconfigure({{"iterations", 2.0}, {"elites", 8.0}, {"plan_sigma", 0.25}, {"comfort_margin", 0.2}}, 0);
  CHECK(applied.size() == 4);
  CHECK(planning.planner().settings().iterations != 2);  // the acting policy changes when it is published to
  agent->publish(*policy);
  CHECK(planning.planner().settings().iterations == 2);
  CHECK(planning.planner().settings().elites == 8);
  CHECK(planning.planner().settings().sigma == Approx(0.25));
  CHECK(planning.planned_bands().front().low == Approx(low_before + 0.2));
  // It still plans, with the new settings.
  const std::vector<double> obs = {1.5, 1.0};
  agents::ActorSlot slot;
  policy->begin_episode(slot);
  const agents::Action action = policy->act({.obs = obs, .ahead = {}, .explore = false, .env_steps = 1000, .steps_left = 0}, slot);
  CHECK(action.continuous.at(0) >= 0.0f);
  // Refused, changing nothing: a size, and elites beyond samples.
  auto refused = [&](agents::Settings changes) {
    try {
      agent->reconfigure(changes, 0);
    } catch (const agents::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK_THAT(refused({{"horizon", 4.0}}), Contains("cannot change"));
  CHECK_THAT(refused({{"samples", 64.0}}), Contains("cannot change"));
  CHECK_THAT(refused({{"elites", 100000.0}}), Contains("elites"));
  agent->publish(*policy);
  CHECK(planning.planner().settings().elites == 8);
}

TEST_CASE("a scheduled band prices the value reached against the range its schedule sets at the step's start; "
          "the planner narrows every band by the margin",
          "[agents][mpc]") {
  agents::MpcConfig config;
  config.comfort_bands = {1, 0.0, 10.0, 1.0};
  config.scheduled_comfort_bands = {0, 2, 20.0, 23.0, 16.0, 26.0, 4.0};
  const std::vector<agents::ComfortBand> bands = agents::comfort_bands_of(config);
  REQUIRE(bands.size() == 2);
  auto reward = [&](double occupied_at_start, double zone_reached) {
    const std::vector<double> start = {21.0, 5.0, occupied_at_start}, reached = {zone_reached, 5.0, 1.0 - occupied_at_start};
    return agents::comfort_reward(bands, [&](int c) { return start[c]; }, [&](int c) { return reached[c]; });
  };
  CHECK(reward(1.0, 19.0) == Approx(-4.0));  // occupied: 1 K below 20
  CHECK(reward(0.0, 19.0) == Approx(0.0));   // empty: 16 to 26, whatever the schedule reached reads
  CHECK(reward(0.0, 15.5) == Approx(-2.0));
  CHECK(reward(1.0, 24.0) == Approx(-4.0));

  config.comfort_margin = 0.5f;
  const agents::PlanningPolicy policy(config, 3, agents::ActionSpace::box({0.0f}, {1.0f}), 1);
  const std::vector<agents::ComfortBand>& planned = policy.planned_bands();
  REQUIRE(planned.size() == 2);
  CHECK(planned[0].low == Approx(0.5));
  CHECK(planned[0].high == Approx(9.5));
  CHECK(planned[1].low == Approx(20.5));
  CHECK(planned[1].high == Approx(22.5));
  CHECK(planned[1].low_off == Approx(16.5));
  CHECK(planned[1].high_off == Approx(25.5));
  config.comfort_margin = 5.0f;  // wider than the bands: each narrows to its middle
  const agents::PlanningPolicy narrow(config, 3, agents::ActionSpace::box({0.0f}, {1.0f}), 1);
  CHECK(narrow.planned_bands()[1].low == Approx(21.5));
  CHECK(narrow.planned_bands()[1].high == Approx(21.5));
}

TEST_CASE("the incumbent's action is among the plans an mpc policy weighs", "[agents][mpc]") {
  // A search too weak to find the best action: three samples of one iteration, drawn close
  // to the box's middle.
  agents::Settings weak = settings();
  weak["samples"] = 3.0;
  weak["elites"] = 1.0;
  weak["iterations"] = 1.0;
  weak["plan_sigma"] = 0.01;
  auto agent = make_mpc(weak);
  auto policy = agent->make_policy(11);
  identify(*agent, *policy, 100);
  // Charge 2.5 in its band [1, 3], at a dear price held: buying nothing keeps it in band
  // for the steps ahead and costs nothing.
  const std::vector<double> obs = {2.5, 3.0};
  auto act = [&](const agents::Action* incumbent) {
    agents::ActorSlot slot;
    policy->begin_episode(slot);
    return policy->act({.obs = obs, .ahead = {}, .explore = false, .env_steps = 1000, .incumbent = incumbent,
                        .steps_left = 0}, slot).continuous.at(0);
  };
  const float searched = act(nullptr);
  CHECK(searched > 0.4f);  // its samples are all near the middle
  const agents::Action nothing{-1, {0.0f}};
  CHECK(act(&nothing) < 0.01f);  // the incumbent's plan is better by the model, and is taken (or bettered)
  // One of another action space is refused.
  const agents::Action wrong{-1, {0.0f, 0.0f}};
  CHECK_THROWS_WITH(act(&wrong), Contains("2 continuous values, expected 1"));

  // With the usual search, an incumbent worse by the model is weighed and left.
  auto searching = make_mpc();
  auto planner = searching->make_policy(11);
  identify(*searching, *planner, 100);
  auto plan = [&](const agents::Action* incumbent) {
    agents::ActorSlot slot;
    planner->begin_episode(slot);
    return planner->act({.obs = obs, .ahead = {}, .explore = false, .env_steps = 1000, .incumbent = incumbent,
                         .steps_left = 0}, slot).continuous.at(0);
  };
  const agents::Action everything{-1, {1.0f}};
  const float own = plan(nullptr);
  CHECK(plan(&everything) == Approx(own).margin(0.1));
  CHECK(own < 0.5f);
}
