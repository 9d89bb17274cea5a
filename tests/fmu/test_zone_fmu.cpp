// The heat-pump zone FMU (envs/fmu/ZONE.md) through its map and weather file: the file's
// weather reaches the observation, heating warms the zone and costs the price times the
// energy, the map's thermostat holds the occupied band, and the planner's settings follow
// from the map.
#include <catch2/catch.hpp>

#include "clients/fmu/fmu_environment.h"

using namespace tcrl;
using namespace tcrl::fmu;

namespace {

struct Zone {
  std::shared_ptr<FmuPackage> package = std::make_shared<FmuPackage>(TCRL_ZONE_FMU);
  std::shared_ptr<const FmuMap> map = std::make_shared<FmuMap>(read_fmu_map(TCRL_ZONE_MAP, package->description()));
  FmuEnvironment env{package, map, "fmu-zone_heat_pump", nullptr};
};

enum Obs { kZone, kSlab, kOutdoor, kSolar, kPrice, kOccupied };

}  // namespace

TEST_CASE("the zone FMU's weather file reaches the observation, and the planner's settings follow from the map", "[fmu]") {
  Zone zone;
  CHECK(zone.env.spec().exogenous == std::vector<int>{kOutdoor, kSolar, kPrice, kOccupied});
  CHECK(zone.map->planner.tariffs == std::vector<double>{kPrice});
  CHECK(zone.map->planner.scheduled_comfort_bands == std::vector<double>{kZone, kOccupied, 20, 23, 17, 26, 0.25});
  REQUIRE(zone.map->boundary->episodes_covered == 120);
  const std::vector<double> obs = zone.env.reset(3);
  const double hour = std::fmod(zone.env.time() / 3600.0, 24.0);
  CHECK(hour == 0.0);  // a drawn day starts at midnight: night tariff, unoccupied
  CHECK(obs[kPrice] == 0.18);
  CHECK(obs[kOccupied] == 0.0);
  CHECK(obs[kSolar] == 0.0);
  const std::vector<double> ahead = zone.env.forecast();
  REQUIRE(ahead.size() == 4u * 96u);
  CHECK(ahead[4 * 22 + 2] == 0.18);   // row k is k + 1 steps ahead: row 23 is 06:00, when the day tariff starts
  CHECK(ahead[4 * 23 + 2] == 0.30);
  CHECK(ahead[4 * 22 + 3] == 0.0);
  CHECK(ahead[4 * 23 + 3] == 1.0);    // and the occupied band
}

TEST_CASE("heating warms the zone and costs the price times the energy", "[fmu]") {
  Zone heated, unheated;
  const std::vector<double> start = heated.env.reset(5);
  unheated.env.reset(5);
  double cost = 0, energy = 0;
  envs::EnvStep warm{}, cold{};
  for (int k = 0; k < 8; ++k) {
    const double price = k == 0 ? start[kPrice] : warm.obs[kPrice];  // the price the step ran with
    warm = heated.env.step({.discrete = -1, .continuous = {1.0}});
    cold = unheated.env.step({.discrete = -1, .continuous = {0.0}});
    const auto totals = heated.env.episode_totals();  // energy, cost, discomfort so far
    CHECK(totals[1].second - cost == Approx(price * (totals[0].second - energy)).epsilon(1e-9));
    energy = totals[0].second;
    cost = totals[1].second;
  }
  CHECK(warm.obs[kZone] > cold.obs[kZone] + 2.0);
  CHECK(warm.obs[kSlab] > cold.obs[kSlab]);
  CHECK(energy > 6.0 * 2.0 / 7.0);  // 2 h at 6 kW thermal, the COP at most 7
  CHECK(unheated.env.episode_totals()[0].second == 0.0);
}

TEST_CASE("the map's thermostat holds the occupied band after the morning", "[fmu]") {
  Zone zone;
  std::vector<double> obs = zone.env.reset(7);
  double worst = 0;
  for (int k = 0; k < 96; ++k) {
    const bool settled = k >= 4 * 9 && k < 4 * 22;  // 09:00 to 22:00: three hours after the set-point rises
    if (settled) worst = std::max(worst, 20.0 - obs[kZone]);
    obs = zone.env.step(zone.env.incumbent_action()).obs;
  }
  CHECK(worst < 0.5);
}
