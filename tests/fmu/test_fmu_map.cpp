// Map files: the cooling map reads as tcrl-cooling's session, and each bad map is refused
// with the file, the line and the fault.
#include <catch2/catch.hpp>

#include "clients/fmu/fmu_describe.h"
#include "clients/fmu/fmu_map.h"
#include "clients/fmu/fmu_package.h"

using namespace tcrl::fmu;
using Catch::Matchers::Contains;

namespace {

const ModelDescription& cooling() {
  static FmuPackage package(TCRL_COOLING_FMU);
  return package.description();
}

const char* const kGoodMap = R"map(step = 900.0
episode_steps = 96
reward = "-(cost + 4*violation)"
observation = [ { name = "T_zone_1", range = [18.0, 27.0] } ]
[action]
discrete = { name = "setpoint_factor", values = [0.95, 1.0, 1.05] }
)map";

std::string map_error(const std::string& text) {
  try {
    parse_fmu_map(text, "bad.toml", cooling());
  } catch (const MapError& e) {
    return e.what();
  }
  return "";
}

// kGoodMap with one line replaced.
std::string with(const std::string& from, const std::string& to) {
  std::string text = kGoodMap;
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("the cooling map mirrors tcrl-cooling's session", "[fmu]") {
  const FmuMap map = read_fmu_map(TCRL_COOLING_MAP, cooling());
  CHECK(map.step == 900.0);
  CHECK(map.episode_steps == 96);
  REQUIRE(map.observation.size() == 7);
  CHECK(map.observation[2].variable->name == "load_1");
  CHECK(map.observation[2].high == 60.0);
  REQUIRE(map.discrete);
  CHECK(map.discrete->values == std::vector<double>{0.95, 0.975, 1.0, 1.025, 1.05});
  REQUIRE(map.continuous.size() == 2);
  REQUIRE(map.start_values.size() == 1);
  CHECK(map.start_values[0].kind == StartValue::Kind::episode_seed);
  CHECK(map.reward.variables().size() == 2);
  CHECK(map.summed.size() == 3);
  // what tcrl-cooling's mpc preset tells the planner: the price at 4, both zones' bands
  CHECK(map.planner.exogenous == std::vector<int>{2, 3, 4, 5, 6});
  CHECK(map.planner.tariffs == std::vector<double>{4.0});
  CHECK(map.planner.comfort_bands == std::vector<double>{0, 21, 24, 1, 1, 21, 24, 1});
  CHECK(map_error(kGoodMap).empty());
}

TEST_CASE("a map naming a variable the FMU lacks lists the near names", "[fmu]") {
  const std::string error = map_error(with("\"T_zone_1\"", "\"T_zone1\""));
  CHECK_THAT(error, Contains("bad.toml:4") && Contains("no variable \"T_zone1\"") && Contains("T_zone_1, T_zone_2"));
}

TEST_CASE("a variable of the wrong causality or type is refused", "[fmu]") {
  CHECK_THAT(map_error(with("name = \"setpoint_factor\"", "name = \"price\"")),
             Contains("price has causality output") && Contains("takes input"));
  const std::string seed_as_action =
      with("discrete = { name = \"setpoint_factor\", values = [0.95, 1.0, 1.05] }",
           "continuous = [ { name = \"seed\", range = [0, 9] } ]");
  CHECK_THAT(map_error(seed_as_action), Contains("seed has causality parameter"));
  CHECK_THAT(map_error(std::string(kGoodMap) + "[parameters]\nT_zone_1 = 22.0\n"),
             Contains("T_zone_1 (causality output") && Contains("cannot be set before initialisation"));
  CHECK_THAT(map_error(std::string(kGoodMap) + "[parameters]\nvalve_1 = \"episode-seed\"\n"),
             Contains("episode-seed goes to an Integer"));
}

TEST_CASE("a range of the wrong length, or upside down, is refused", "[fmu]") {
  CHECK_THAT(map_error(with("range = [18.0, 27.0]", "range = [18.0, 22.0, 27.0]")),
             Contains("bad.toml:4") && Contains("range has 3 values; it takes two"));
  CHECK_THAT(map_error(with("range = [18.0, 27.0]", "range = [27.0, 18.0]")), Contains("must have low < high"));
  CHECK_THAT(map_error(with("range = [18.0, 27.0]", "range = \"wide\"")), Contains("must be a list of numbers"));
}

TEST_CASE("a reward that does not parse or names an unknown variable is refused", "[fmu]") {
  CHECK_THAT(map_error(with("-(cost + 4*violation)", "-(cost + 4*")), Contains("bad.toml:3") && Contains("does not parse"));
  CHECK_THAT(map_error(with("-(cost + 4*violation)", "-(cost + 4*violaton)")),
             Contains("uses violaton, which the FMU does not have") && Contains("violation"));
  CHECK_THAT(map_error(with("reward = \"-(cost + 4*violation)\"", "reward = 3")), Contains("reward must be a string"));
}

TEST_CASE("an incumbent that does not match the action is refused", "[fmu]") {
  CHECK_THAT(map_error(std::string(kGoodMap) + "[incumbent]\ncontinuous = [\"0\"]\n"),
             Contains("[incumbent] needs discrete"));
  CHECK_THAT(map_error(std::string(kGoodMap) + "[incumbent]\ndiscrete = \"1\"\ncontinuous = [\"0\"]\n"),
             Contains("must list 0 formulas"));
  CHECK_THAT(map_error(std::string(kGoodMap) + "[incumbent]\ndiscrete = \"T_zone > 3\"\n"),
             Contains("uses T_zone, which the FMU does not have"));
  CHECK(map_error(std::string(kGoodMap) + "[incumbent]\ndiscrete = \"T_zone_1 > 23 ? 0.95 : 1.0\"\n").empty());
}

TEST_CASE("a map that is not TOML, misspells a key or lacks a part is refused", "[fmu]") {
  CHECK_THAT(map_error("step = = 3\n"), Contains("bad.toml:1") && Contains("not valid TOML"));
  CHECK_THAT(map_error(with("episode_steps", "episode_step")), Contains("no key \"episode_step\""));
  CHECK_THAT(map_error(with("[action]\ndiscrete = { name = \"setpoint_factor\", values = [0.95, 1.0, 1.05] }\n", "")),
             Contains("no [action] table"));
  CHECK_THAT(map_error(with("values = [0.95, 1.0, 1.05]", "values = [0.95]")), Contains("at least two choices"));
}

TEST_CASE("the starter map of tcrl-fmu --describe is a map tcrl-fmu reads", "[fmu]") {
  const std::string text = starter_map(cooling(), "cooling_plant.fmu");
  const FmuMap map = parse_fmu_map(text, "starter.toml", cooling());
  CHECK(map.observation.size() == 11);  // every numeric output but the reward
  CHECK(map.reward.text() == "reward");
  CHECK_THAT(describe_variables(cooling()), Contains("setpoint_factor") && Contains("EUR/kWh"));
}

TEST_CASE("a map's [planner] names the planner's prices and comfort bands by observed variable", "[fmu]") {
  const std::string observed = "observation = [ { name = \"T_zone_1\", range = [18.0, 27.0] }, "
                               "{ name = \"price\", range = [0, 0.5] }, { name = \"hour_sin\", range = [-1, 1] } ]\n";
  const std::string map = with("observation = [ { name = \"T_zone_1\", range = [18.0, 27.0] } ]\n", observed) +
                          "[planner]\ntariffs = [\"price\"]\ncomfort = [\n"
                          "  { name = \"T_zone_1\", low = 21.0, high = 24.0, price = 1.0 },\n"
                          "  { name = \"T_zone_1\", schedule = \"hour_sin\", low = 21.0, high = 23.0, low_off = 18, "
                          "high_off = 26, price = 0.5 },\n]\n";
  const FmuMap parsed = parse_fmu_map(map, "planner.toml", cooling());
  CHECK(parsed.planner.tariffs == std::vector<double>{1.0});
  CHECK(parsed.planner.comfort_bands == std::vector<double>{0.0, 21.0, 24.0, 1.0});
  CHECK(parsed.planner.scheduled_comfort_bands == std::vector<double>{0.0, 2.0, 21.0, 23.0, 18.0, 26.0, 0.5});
  CHECK(parse_fmu_map(kGoodMap, "plain.toml", cooling()).planner.tariffs.empty());

  auto refused = [&](const std::string& planner) {
    return map_error(with("observation = [ { name = \"T_zone_1\", range = [18.0, 27.0] } ]\n", observed) +
                     "[planner]\n" + planner);
  };
  CHECK_THAT(refused("tariffs = [\"load_1\"]\n"),
             Contains("bad.toml:8") && Contains("load_1 is not in the observation (it has T_zone_1, price, hour_sin)"));
  CHECK_THAT(refused("comfort = [ { name = \"T_zone_1\", low = 24.0, high = 21.0, price = 1.0 } ]\n"),
             Contains("low < high"));
  CHECK_THAT(refused("comfort = [ { name = \"T_zone_1\", low = 21.0, high = 24.0 } ]\n"), Contains("needs price"));
  CHECK_THAT(refused("comfort = [ { name = \"T_zone_1\", schedule = \"price\", low = 21.0, high = 24.0, price = 1 } ]\n"),
             Contains("needs low_off"));
  CHECK_THAT(refused("comfort = [ { name = \"T_zone_1\", low = 21.0, high = 24.0, price = -1 } ]\n"), Contains(">= 0"));
  CHECK_THAT(refused("horizon = 4\n"), Contains("[planner] has no key \"horizon\""));
  CHECK_THAT(refused("exogenous = [\"load_2\"]\n"), Contains("planner.exogenous: load_2 is not in the observation"));
}
