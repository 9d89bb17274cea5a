// The heat-pump office: its documented equations, its variants, its tuned-thermostat
// family, and an oracle no worse than a thermostat on the same day.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "bench/plants/heating_oracle.h"
#include "envs/environment.h"
#include "envs/heating.h"
#include "envs/heating_rule.h"

using namespace tcrl;
using envs::HeatingPlant;

namespace {

// An observation at an hour with a zone and an outdoor temperature (the rest plausible).
std::vector<double> obs_at(double hour, double zone, double outdoor, double price) {
  const double angle = 2.0 * std::numbers::pi * hour / 24.0;
  return {zone, zone + 1.0, outdoor, 0.0, 0.0, price, std::sin(angle), std::cos(angle),
          hour >= 7.0 && hour < 19.0 ? 1.0 : 0.0};
}

double day_cost(HeatingPlant plant, const envs::HeatingRule& rule) {
  double cost = 0;
  auto obs = plant.observation();
  for (int t = 0; t < HeatingPlant::kStepsPerDay; ++t) {
    const auto r = plant.step(rule.act({obs.begin(), obs.end()}));
    cost -= r.reward;
    obs = r.obs;
  }
  return cost;
}

}  // namespace

TEST_CASE("the heat-pump office follows its documented equations", "[envs][heating]") {
  HeatingPlant plant;
  // Midnight (unoccupied), zone 18 °C, slab 20 °C, a day mean of 0 °C, no noise, no sun.
  plant.set_state({18.0, 20.0, 0.0, 0.0, 0.0, 0.0});
  const HeatingPlant::Inputs in = plant.inputs();
  const double outdoor = 4.0 * std::cos(2.0 * std::numbers::pi * (0.0 - 15.0) / 24.0);
  CHECK(in.outdoor == Approx(outdoor));
  CHECK(in.price == 18.0);
  CHECK_FALSE(in.occupied);
  // Stage 2, a quarter of the heat to the slab (split -0.5).
  const auto r = plant.step({2.0, -0.5});
  const double cop = 0.45 * (42.0 + 273.15) / (42.0 - outdoor);
  CHECK(HeatingPlant::cop(2.0, outdoor) == Approx(cop));
  const double heat = 2.0 * 3667.0, electric = heat / cop + 200.0 * 0.75;
  const double zone = 18.0 + 0.25 / 2000.0 * (250.0 * (outdoor - 18.0) + 800.0 * (20.0 - 18.0) + 0.75 * heat + 200.0);
  const double slab = 20.0 + 0.25 / 15000.0 * (800.0 * (18.0 - 20.0) + 0.25 * heat);
  CHECK(r.obs[0] == Approx(zone).margin(1e-12));
  CHECK(r.obs[1] == Approx(slab).margin(1e-12));
  CHECK(r.obs[3] == Approx(electric));
  CHECK(r.obs[4] == Approx(electric * 0.25));  // Wh today
  // Inside the unoccupied band (16-26 °C): the cost alone, in cents.
  CHECK(r.reward == Approx(-electric * 0.25 / 1000.0 * 18.0));
  // Efficiency falls with the stage and with the cold.
  CHECK(HeatingPlant::cop(3.0, 0.0) < HeatingPlant::cop(1.0, 0.0));
  CHECK(HeatingPlant::cop(1.0, -8.0) < HeatingPlant::cop(1.0, 5.0));
}

TEST_CASE("the heat-pump office is seeded, a day long, and checks its actions per variant", "[envs][heating]") {
  auto a = envs::make_environment("heating"), b = envs::make_environment("heating");
  CHECK(a->reset(7) == b->reset(7));
  int steps = 0;
  for (bool done = false; !done; ++steps) {
    const auto ra = a->step({2, {0.3}}), rb = b->step({2, {0.3}});
    CHECK(ra.obs == rb.obs);
    done = ra.truncated;
  }
  CHECK(steps == 96);
  CHECK_THROWS_AS(envs::make_environment("heating")->step({4, {0.0}}), std::invalid_argument);
  CHECK_THROWS_AS(envs::make_environment("heating")->step({1, {}}), std::invalid_argument);
  CHECK_THROWS_AS(envs::make_environment("heating-stage")->step({1, {0.0}}), std::invalid_argument);
  CHECK_NOTHROW(envs::make_environment("heating-stage")->step({3, {}}));
  CHECK_NOTHROW(envs::make_environment("heating-modulating")->step({-1, {0.5}}));
  // The modulating variant's +1 is the full level, -1 off.
  auto full = envs::make_environment("heating-modulating"), stage3 = envs::make_environment("heating-stage");
  full->reset(3);
  stage3->reset(3);
  CHECK(full->step({-1, {1.0}}).obs == stage3->step({3, {}}).obs);
}

TEST_CASE("the thermostat family starts early on cold days, stages by the error and sets back at the peak",
          "[envs][heating]") {
  envs::HeatingRule rule;
  rule.occupied_setpoint = 21.0;
  rule.setback = 16.0;
  rule.stage_band = 1.0;
  rule.lead_hours = 1.0;
  rule.lead_per_kelvin = 0.2;
  rule.split_occupied = -1.0;
  rule.split_other = 0.5;
  rule.peak_setback = 1.0;
  rule.night_charge = 2.0;
  // 4:00 at -5 °C: the lead is 1 + 0.2·20 = 5 h, so heating to 21 °C has begun: 3 stages for 18.5 °C.
  auto a = rule.act(obs_at(4.0, 18.5, -5.0, 18.0));
  CHECK(a.level == 3.0);
  CHECK(a.split == 0.5);
  // The same hour at 12 °C: a lead of 1.6 h, not yet; the cheap night charges to 18 °C: stage 0 at 18.5.
  CHECK(rule.act(obs_at(4.0, 18.5, 12.0, 18.0)).level == 0.0);
  CHECK(rule.act(obs_at(4.0, 17.2, 12.0, 18.0)).level == 1.0);
  // Occupied midday, 0.4 K below the set-point: one stage, all through the fan coil.
  a = rule.act(obs_at(12.0, 20.6, 0.0, 32.0));
  CHECK(a.level == 1.0);
  CHECK(a.split == -1.0);
  // The evening peak sets back 1 K: 20.6 °C is then warm enough.
  CHECK(rule.act(obs_at(18.0, 20.6, 0.0, 48.0)).level == 0.0);
  const auto v = rule.to_vector();
  CHECK(envs::HeatingRule::from_vector({v.begin(), v.end()}).to_vector() == v);
  CHECK_THROWS_AS(envs::HeatingRule::from_vector({1.0}), std::invalid_argument);
}

TEST_CASE("the heating oracle's day costs no more than a thermostat's, and its table agrees with its run",
          "[envs][heating][oracle]") {
  bench::HeatingOracleGrid grid;
  grid.zone_step = 0.2;  // coarse, for speed; the benchmark runs 0.1
  grid.slab_step = 0.4;
  envs::HeatingRule thermostat;  // hugs the bands, starts early, all through the fan coil
  thermostat.occupied_setpoint = 20.4;
  thermostat.setback = 16.2;
  thermostat.stage_band = 0.4;
  thermostat.lead_hours = 1.0;
  thermostat.lead_per_kelvin = 0.1;
  thermostat.split_occupied = thermostat.split_other = -1.0;
  for (std::uint64_t seed : {5u, 6u}) {
    HeatingPlant plant;
    plant.reset(seed);
    const double rule = day_cost(plant, thermostat);
    const bench::HeatingOracleDay day = bench::heating_oracle_day(plant, grid);
    INFO("seed " << seed << ": thermostat " << rule << ", oracle " << day.run_cost() << ", table " << day.table_cost);
    CHECK(day.run_cost() < rule);
    CHECK(day.table_cost == Approx(day.run_cost()).epsilon(0.03));
    CHECK(plant.elapsed_steps() == HeatingPlant::kStepsPerDay);
  }
}

TEST_CASE("the heating forecast MPC plans on what a forecast knows: its night is the same whatever the day's sun, "
          "and its day comes near the oracle's",
          "[envs][heating][oracle]") {
  bench::HeatingOracleGrid grid;
  grid.zone_step = 0.4;  // coarse, for speed; the benchmark runs 0.1
  grid.slab_step = 0.8;
  grid.split_levels = 5;
  constexpr int kReplan = 8, kSunriseStep = 32;  // 8:00
  HeatingPlant cloudy, sunny;
  cloudy.reset(4);  // a day whose night an MPC that knew the sun would run otherwise
  sunny.reset(4);   // the same outdoor noise to come
  HeatingPlant::State start = cloudy.state();
  start[5] = 0.0;
  cloudy.set_state(start);
  start[5] = HeatingPlant::kMaxSolarPeak;
  sunny.set_state(start);
  bench::heating_forecast_mpc_day(cloudy, grid, kReplan, kSunriseStep);
  bench::heating_forecast_mpc_day(sunny, grid, kReplan, kSunriseStep);
  for (int i : {0, 1, 4}) CHECK(cloudy.state()[i] == sunny.state()[i]);  // zone, slab, outdoor noise: the same actions until the sun shows

  for (std::uint64_t seed : {5u, 6u}) {
    HeatingPlant plant, copy;
    plant.reset(seed);
    copy.reset(seed);
    const double oracle = bench::heating_oracle_day(copy, grid).run_cost();
    const bench::HeatingOracleDay day = bench::heating_forecast_mpc_day(plant, grid, kReplan);
    INFO("seed " << seed << ": oracle " << oracle << ", forecast MPC " << day.run_cost());
    CHECK(day.run_cost() < oracle * 1.03);
    CHECK(plant.elapsed_steps() == HeatingPlant::kStepsPerDay);
  }
  HeatingPlant plant;
  CHECK_THROWS_AS(bench::heating_forecast_mpc_day(plant, grid, 0), std::invalid_argument);
}

TEST_CASE("the heating forecast MPC on observations alone runs two days that read the same outdoor temperature "
          "alike, whatever their day mean and sun",
          "[envs][heating][oracle]") {
  bench::HeatingOracleGrid grid;
  grid.zone_step = 0.4;
  grid.slab_step = 0.8;
  grid.split_levels = 5;
  constexpr int kReplan = 8, kSteps = 1;  // the first decision, 0:00
  HeatingPlant warm_day, cold_day;  // 10 K below a mean of 8 °C under a clear sky, or a dull day of -2 °C
  warm_day.set_state({18.0, 19.0, 0.0, 8.0, -10.0, 2000.0});
  cold_day.set_state({18.0, 19.0, 0.0, -2.0, 0.0, 0.0});
  REQUIRE(cold_day.inputs().outdoor == Approx(warm_day.inputs().outdoor));
  HeatingPlant cold_copy = cold_day, warm_copy = warm_day;
  bench::heating_forecast_mpc_day(cold_day, grid, kReplan, kSteps, bench::HeatingForecast::kObserved);
  bench::heating_forecast_mpc_day(warm_day, grid, kReplan, kSteps, bench::HeatingForecast::kObserved);
  CHECK(cold_day.last_cost().energy_kwh == warm_day.last_cost().energy_kwh);  // the same action
  CHECK(cold_day.state()[0] == warm_day.state()[0]);
  CHECK(cold_day.state()[1] == warm_day.state()[1]);
  // Told the day mean, the MPC runs them otherwise.
  bench::heating_forecast_mpc_day(cold_copy, grid, kReplan, kSteps, bench::HeatingForecast::kDayAhead);
  bench::heating_forecast_mpc_day(warm_copy, grid, kReplan, kSteps, bench::HeatingForecast::kDayAhead);
  CHECK(cold_copy.last_cost().energy_kwh != warm_copy.last_cost().energy_kwh);

  for (std::uint64_t seed : {5u, 6u}) {
    HeatingPlant plant, copy;
    plant.reset(seed);
    copy.reset(seed);
    const double oracle = bench::heating_oracle_day(copy, grid).run_cost();
    const double observed =
        bench::heating_forecast_mpc_day(plant, grid, kReplan, HeatingPlant::kStepsPerDay, bench::HeatingForecast::kObserved)
            .run_cost();
    INFO("seed " << seed << ": oracle " << oracle << ", forecast MPC on observations " << observed);
    CHECK(observed < oracle * 1.05);  // the coarse grid's oracle is no exact bound, but near
  }
}

TEST_CASE("the heat-pump office forecasts its exogenous signals to the day's end as a day-ahead forecast would",
          "[envs][heating]") {
  HeatingPlant plant;
  plant.reset(21);
  for (int t = 0; t < 10; ++t) plant.step({1.0, 0.0});
  const HeatingPlant::State now = plant.state();
  const std::vector<HeatingPlant::Obs> ahead = plant.expected_observations();
  REQUIRE(ahead.size() == static_cast<std::size_t>(HeatingPlant::kStepsPerDay - 10));
  const HeatingPlant::Obs current = plant.observation();
  for (int c = 0; c < HeatingPlant::kObsDim; ++c) CHECK(ahead[0][c] == Approx(current[c]));
  for (std::size_t k = 0; k < ahead.size(); ++k) {
    // The outdoor temperature: the day's mean and swing, the deviation seen now decaying.
    HeatingPlant expected;
    expected.set_state({0.0, 0.0, now[2] + static_cast<double>(k), now[3],
                        now[4] * std::pow(HeatingPlant::kOutdoorNoiseDecay, static_cast<double>(k)), 0.0});
    const HeatingPlant::Obs at = expected.observation();
    CHECK(ahead[k][2] == Approx(at[2]));
    for (int c : {5, 6, 7, 8}) CHECK(ahead[k][c] == Approx(at[c]));
    for (int c : {0, 1, 3, 4}) CHECK(ahead[k][c] == current[c]);  // not forecast: not exogenous
  }
  // The env gives the rows after the current one, the exogenous components only.
  auto env = envs::make_environment("heating");
  env->reset(21);
  REQUIRE(env->spec().exogenous == std::vector<int>(HeatingPlant::kExogenous.begin(), HeatingPlant::kExogenous.end()));
  CHECK(env->forecast().size() == (HeatingPlant::kStepsPerDay - 1) * HeatingPlant::kExogenous.size());
}
