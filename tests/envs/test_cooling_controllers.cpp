// The cooling plant's reference controllers: the tunable rule does what its parameters
// say, and the oracle's day is no worse than any rule's on the same day.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "bench/plants/cooling_identification.h"
#include "bench/plants/cooling_oracle.h"
#include "envs/cooling_rule.h"
#include "envs/environment.h"

using namespace tcrl;

namespace {

// An observation at an hour, with zone temperatures and a price.
std::vector<double> obs_at(double hour, double t1, double t2, double price) {
  const double angle = 2.0 * std::numbers::pi * hour / 24.0;
  return {t1, t2, 20.0, 15.0, price, std::sin(angle), std::cos(angle)};
}

double day_cost(envs::CoolingPlant plant, const envs::CoolingRule* rule) {
  double cost = 0;
  auto obs = plant.observation();
  for (int t = 0; t < envs::CoolingPlant::kStepsPerDay; ++t) {
    const std::vector<double> o(obs.begin(), obs.end());
    const auto r = plant.step(rule ? rule->act(o) : envs::cooling_baseline(o));
    cost -= r.reward;
    obs = r.obs;
  }
  return cost;
}

}  // namespace

TEST_CASE("the tunable cooling rule opens valves in its band, pre-cools before occupancy and sets up at the peak",
          "[envs][cooling]") {
  envs::CoolingRule rule;
  rule.valve_closed = 22.0;
  rule.valve_band = 2.0;
  rule.supply = 12.0;
  rule.supply_hot = 6.0;
  rule.precool_hours = 3.0;
  rule.precool_shift = 1.0;
  rule.precool_supply = 8.0;
  rule.peak_shift = 0.5;
  rule.peak_supply = 14.0;
  // Midday at 23 °C: half open, the usual supply.
  auto a = rule.act(obs_at(12.0, 23.0, 22.0, 0.24));
  CHECK(a.valve[0] == Approx(0.0));
  CHECK(a.valve[1] == Approx(-1.0));
  CHECK(envs::CoolingPlant::supply_temperature(a.setpoint) == Approx(12.0));
  // 5:00 is within 3 h of 7:00: the band lies 1 K lower and the supply is colder.
  a = rule.act(obs_at(5.0, 23.0, 22.0, 0.12));
  CHECK(a.valve[0] == Approx(1.0));  // open (23 - 21) / 2: fully
  CHECK(envs::CoolingPlant::supply_temperature(a.setpoint) == Approx(8.0));
  // 3:00 is not: the usual band.
  CHECK(rule.act(obs_at(3.0, 23.0, 22.0, 0.12)).valve[0] == Approx(0.0));
  // The evening peak: the band lies 0.5 K higher, the supply is warmer.
  a = rule.act(obs_at(18.0, 23.0, 22.0, 0.40));
  CHECK(a.valve[0] == Approx(-0.5));  // open (23 - 22.5) / 2 = a quarter
  CHECK(envs::CoolingPlant::supply_temperature(a.setpoint) == Approx(14.0));
  // A zone beyond its fully-open point: the hot supply.
  CHECK(envs::CoolingPlant::supply_temperature(rule.act(obs_at(12.0, 24.5, 22.0, 0.24)).setpoint) == Approx(6.0));
  // Parameters in and out.
  const auto v = rule.to_vector();
  CHECK(envs::CoolingRule::from_vector({v.begin(), v.end()}).to_vector() == v);
  CHECK_THROWS_AS(envs::CoolingRule::from_vector({1.0, 2.0}), std::invalid_argument);
  CHECK_THROWS_AS(envs::CoolingRule::from_vector({1, 2, 3, 4, 5, 6, 7, 8, NAN}), std::invalid_argument);
  CHECK(envs::nearest_setpoint(9.1) == 2);  // 10 °C
  CHECK(envs::nearest_setpoint(100.0) == 4);
}

TEST_CASE("the oracle's day costs no more than a rule's on the same day, and its table agrees with its run",
          "[envs][cooling][oracle]") {
  bench::OracleGrid grid;
  grid.zone_step = 0.2;  // coarse, for speed; the benchmark runs 0.1
  envs::CoolingRule tuned_by_hand;  // pre-cools at night and lets the zones warm in the peak
  tuned_by_hand.valve_closed = 23.0;
  tuned_by_hand.valve_band = 0.8;
  tuned_by_hand.supply = 14.0;
  tuned_by_hand.supply_hot = 12.0;
  tuned_by_hand.precool_hours = 6.0;
  tuned_by_hand.precool_shift = 2.0;
  tuned_by_hand.precool_supply = 12.0;
  for (std::uint64_t seed : {3u, 4u}) {
    envs::CoolingPlant plant;
    plant.reset(seed);
    const double baseline = day_cost(plant, nullptr), rule = day_cost(plant, &tuned_by_hand);
    const bench::OracleDay day = bench::oracle_day(plant, grid);
    INFO("seed " << seed << ": baseline " << baseline << ", rule " << rule << ", oracle " << day.run_cost());
    CHECK(day.run_cost() < rule);
    CHECK(rule < baseline);
    CHECK(day.table_cost == Approx(day.run_cost()).epsilon(0.03));
    CHECK(plant.elapsed_steps() == envs::CoolingPlant::kStepsPerDay);  // it ran the day on the plant
  }
}

TEST_CASE("the cooling forecast MPC plans on what it can know: its first action is the same whatever the loads to "
          "come, and its day comes near the oracle's",
          "[envs][cooling][oracle]") {
  bench::OracleGrid grid;
  grid.zone_step = 0.4;  // coarse, for speed; the benchmark runs 0.1
  grid.valve_levels = 5;
  constexpr int kReplan = 8;
  envs::CoolingPlant one, other;
  one.reset(1);
  other.reset(2);  // other load noise to come
  other.set_state(one.state());
  bench::forecast_mpc_day(one, grid, kReplan, 1);
  bench::forecast_mpc_day(other, grid, kReplan, 1);
  CHECK(one.state()[0] == other.state()[0]);  // the same first action on the same present
  CHECK(one.state()[1] == other.state()[1]);
  CHECK(one.state()[3] != other.state()[3]);  // while the loads go their own ways

  for (std::uint64_t seed : {3u, 4u}) {
    envs::CoolingPlant plant, copy;
    plant.reset(seed);
    copy.reset(seed);
    const double oracle = bench::oracle_day(copy, grid).run_cost();
    const bench::OracleDay day = bench::forecast_mpc_day(plant, grid, kReplan);
    INFO("seed " << seed << ": oracle " << oracle << ", forecast MPC " << day.run_cost());
    CHECK(day.run_cost() < oracle * 1.03);
    CHECK(plant.elapsed_steps() == envs::CoolingPlant::kStepsPerDay);
  }
}

TEST_CASE("the identified grey-box model recovers the cooling plant from perturbed incumbent days, and refuses data "
          "that do not determine it",
          "[envs][cooling][identification]") {
  const envs::Incumbent baseline = envs::make_incumbent("cooling", std::nullopt);
  const bench::IdentificationDays data = bench::identification_days(baseline, 7, 2, bench::Perturbation{});
  REQUIRE(data.records.size() == 2u * envs::CoolingPlant::kStepsPerDay);
  const bench::IdentifiedCooling model(data.records);
  CHECK(model.zone_rmse() < 1e-9);  // the plant is in the model's class: the fit is exact
  CHECK(model.power_rmse() < 1e-9);
  // Away from the data too: every set-point, valve and zone temperature on a grid.
  for (int site = 0; site < envs::CoolingPlant::kSites; ++site) {
    for (int k = 0; k < envs::CoolingPlant::kSetpoints; ++k) {
      const double supply = envs::CoolingPlant::supply_temperature(k);
      for (double zone : {20.0, 22.5, 25.5}) {
        for (double valve : {-1.0, -0.2, 0.6, 1.0}) {
          const auto want = envs::CoolingPlant::site_step(site, zone, 30.0, supply, valve);
          const auto got = model.site_step(site, zone, 30.0, supply, valve);
          CHECK(got.next_zone == Approx(want.next_zone).margin(1e-9));
          CHECK(got.electric_kw == Approx(want.electric_kw).margin(1e-8));
          CHECK(got.violation_k == Approx(want.violation_k).margin(1e-9));
        }
      }
    }
  }
  // The incumbent alone keeps the set-point where its rule puts it: the other set-points'
  // power is not determined, and the fit says so instead of guessing.
  const auto unperturbed = bench::identification_days(baseline, 7, 2, bench::Perturbation{0.0, 0.0});
  CHECK_THROWS_WITH(bench::IdentifiedCooling(unperturbed.records), Catch::Contains("do not determine the power model"));
  const std::vector<bench::CoolingRecord> few(data.records.begin(), data.records.begin() + 10);
  CHECK_THROWS_WITH(bench::IdentifiedCooling(few), Catch::Contains("20 or more steps"));
}
