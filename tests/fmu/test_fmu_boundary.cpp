// A map's [boundary]: inputs set every step from a CSV file. On the cooling FMU the two
// valves are driven from a file while the session sets only the set-point: the plant then
// runs as tcrl-cooling does with those valves, the observed valve is the session's
// exogenous signal, its forecast is the file's (exactly, or with the map's error), and
// drawn episode starts land on whole days the file covers. Each bad [boundary] is refused
// with the file, the line and the fault.
#include <fstream>
#include <set>

#include <catch2/catch.hpp>

#include "clients/fmu/fmu_environment.h"
#include "envs/environment.h"
#include "fmu_files.h"

using namespace tcrl;
using namespace tcrl::fmu;
using namespace tcrl::fmu::testing;
using Catch::Matchers::Contains;

namespace {

constexpr double kStep = 900.0;
constexpr int kDaySteps = 96;

// valve_1 at step k of the file's time (one row a step, over `days` days).
double valve_1_at(int k) { return std::sin(0.07 * k); }
double valve_2_at(int k) { return k % 7 < 3 ? 1.0 : -0.5; }

void write_valves(const std::filesystem::path& path, int days) {
  std::ofstream out(path);
  out.precision(17);
  out << "time,valve_1,valve_2\n";
  for (int k = 0; k <= days * kDaySteps; ++k) out << k * kStep << ',' << valve_1_at(k) << ',' << valve_2_at(k) << '\n';
}

// The set-point is the session's; the valves come from the file; valve_1 is observed.
std::string valve_map(const std::string& boundary) {
  return "step = 900.0\nepisode_steps = 96\nreward = \"-(cost + 4*violation)\"\n"
         "observation = [ { name = \"T_zone_1\", range = [18.0, 27.0] }, { name = \"valve_1\", range = [-1, 1] },\n"
         "  { name = \"T_zone_2\", range = [18.0, 27.0] } ]\n"
         "[action]\ndiscrete = { name = \"setpoint_factor\", values = [0.95, 0.975, 1.0, 1.025, 1.05] }\n"
         "[parameters]\nseed = \"episode-seed\"\n"
         "[boundary]\n" + boundary;
}

struct ValveFmu {
  ScratchDir dir;
  std::shared_ptr<FmuPackage> package = std::make_shared<FmuPackage>(TCRL_COOLING_FMU);
  std::shared_ptr<const FmuMap> map;

  explicit ValveFmu(const std::string& boundary, int days = 3) {
    write_valves(dir.path() / "valves.csv", days);
    map = std::make_shared<FmuMap>(parse_fmu_map(valve_map(boundary), (dir.path() / "valves.toml").string(),
                                                 package->description()));
  }
  std::unique_ptr<FmuEnvironment> env() const { return std::make_unique<FmuEnvironment>(package, map, "fmu-valves", nullptr); }
};

std::string map_error(const std::string& boundary, int days = 3) {
  try {
    ValveFmu fmu(boundary, days);
  } catch (const MapError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("boundary inputs drive the FMU every step, as the plant runs with those inputs", "[fmu]") {
  ValveFmu fmu("file = \"valves.csv\"\n");  // relative to the map's directory
  auto env = fmu.env();
  CHECK(env->spec().exogenous == std::vector<int>{1});
  auto plant = envs::make_environment("cooling");
  std::vector<double> obs = env->reset(4);
  plant->reset(4);
  CHECK(obs[1] == Approx(valve_1_at(0)));
  double worst = 0;
  for (int k = 0; k < kDaySteps; ++k) {
    // the valves as the file has them at the step's start
    const envs::EnvStep expected = plant->step({.discrete = k % 5, .continuous = {valve_1_at(k), valve_2_at(k)}});
    const envs::EnvStep step = env->step({.discrete = k % 5, .continuous = {}});
    worst = std::max({worst, std::abs(step.obs[0] - expected.obs[0]), std::abs(step.obs[2] - expected.obs[1]),
                      std::abs(step.reward - expected.reward)});
    REQUIRE(step.obs[1] == Approx(valve_1_at(k + 1)).margin(1e-12));  // the value the next step runs with
  }
  CHECK(worst <= 1e-9);
}

TEST_CASE("the observed boundary inputs are forecast from the file to the episode's end", "[fmu]") {
  SECTION("exactly, without an error") {
    ValveFmu fmu("file = \"valves.csv\"\n");
    auto env = fmu.env();
    env->reset(1);
    for (int k = 0; k < 3; ++k) env->step({.discrete = 2, .continuous = {}});
    const std::vector<double> rows = env->forecast();
    REQUIRE(rows.size() == static_cast<std::size_t>(kDaySteps - 3));
    for (std::size_t r = 0; r < rows.size(); ++r) CHECK(rows[r] == Approx(valve_1_at(static_cast<int>(r) + 4)).margin(1e-12));
    for (int k = 3; k < kDaySteps - 1; ++k) env->step({.discrete = 2, .continuous = {}});
    CHECK(env->forecast().size() == 1);  // the last action's next observation
    env->step({.discrete = 2, .continuous = {}});
    CHECK(env->forecast().empty());
  }
  SECTION("at most the longest plan's rows, however long the episode") {
    ScratchDir dir;
    write_valves(dir.path() / "valves.csv", 30);
    std::string text = valve_map("file = \"valves.csv\"\n");
    text.replace(text.find("episode_steps = 96"), 18, "episode_steps = 2880");
    auto package = std::make_shared<FmuPackage>(TCRL_COOLING_FMU);
    auto map = std::make_shared<FmuMap>(parse_fmu_map(text, (dir.path() / "m.toml").string(), package->description()));
    FmuEnvironment env(package, map, "fmu-valves", nullptr);
    env.reset(1);
    CHECK(env.forecast().size() == 1000u);
  }
  SECTION("with the map's error: a random walk, the same within a step, growing with the lead") {
    ValveFmu fmu("file = \"valves.csv\"\nforecast_error = { valve_1 = 0.4 }\n");
    auto env = fmu.env();
    env->reset(2);
    double near = 0, far = 0;
    for (int k = 0; k < 40; ++k) {
      const std::vector<double> rows = env->forecast();
      REQUIRE(rows == env->forecast());
      REQUIRE(rows.size() == static_cast<std::size_t>(kDaySteps - k));
      const double first = rows.front() - valve_1_at(k + 1), last = rows[49] - valve_1_at(k + 50);
      near += first * first;
      far += last * last;
      env->step({.discrete = 2, .continuous = {}});
    }
    // a day ahead the standard deviation is 0.4; one step ahead it is 0.4 * sqrt(1/96)
    CHECK(std::sqrt(far / 40) == Approx(0.4 * std::sqrt(50.0 / kDaySteps)).epsilon(0.35));
    CHECK(std::sqrt(near / 40) < 0.15);
    CHECK(near > 0);
  }
}

TEST_CASE("drawn episode starts land on whole episodes within the file, reproducibly", "[fmu]") {
  ValveFmu fmu("file = \"valves.csv\"\nepisode_start = \"drawn\"\n", 4);
  REQUIRE(fmu.map->boundary->episodes_covered == 4);
  auto one = fmu.env(), two = fmu.env();
  std::set<double> starts;
  for (int e = 0; e < 12; ++e) {
    const std::vector<double> a = e == 0 ? one->reset(9) : one->reset();
    const std::vector<double> b = e == 0 ? two->reset(9) : two->reset();
    CHECK(one->time() == two->time());
    CHECK(a == b);
    const double day = one->time() / (kStep * kDaySteps);
    REQUIRE(day == std::round(day));
    REQUIRE(day >= 0);
    REQUIRE(day < 4);
    starts.insert(day);
    const int k = static_cast<int>(day) * kDaySteps;
    CHECK(a[1] == Approx(valve_1_at(k)).margin(1e-12));  // the file's value at the episode's start
    CHECK(one->forecast().front() == Approx(valve_1_at(k + 1)).margin(1e-12));
  }
  CHECK(starts.size() >= 3);
}

TEST_CASE("a bad [boundary] is refused with the file, the line and the fault", "[fmu]") {
  CHECK_THAT(map_error("file = \"missing.csv\"\n"), Contains("valves.toml:11") && Contains("missing.csv: cannot read"));
  CHECK_THAT(map_error("file = 3\n"), Contains("boundary.file must name a CSV file"));
  CHECK_THAT(map_error("file = \"valves.csv\"\nepisode_start = \"later\"\n"), Contains("valves.toml:12") &&
                                                                                 Contains("\"fixed\"") && Contains("\"drawn\""));
  CHECK_THAT(map_error("file = \"valves.csv\"\nforecast_error = { valve_9 = 1 }\n"),
             Contains("valve_9 is not a column of boundary.file"));
  CHECK_THAT(map_error("file = \"valves.csv\"\nforecast_error = { valve_1 = -1 }\n"), Contains("must be >= 0"));
  CHECK_THAT(map_error("file = \"valves.csv\"\nshift = 1\n"), Contains("[boundary] has no key \"shift\""));
  // a file shorter than an episode cannot give drawn starts
  CHECK_THAT(map_error("file = \"valves.csv\"\nepisode_start = \"drawn\"\n", 0), Contains("needs the file to cover an episode"));
  // the action's own input is not a boundary input
  {
    ScratchDir dir;
    std::ofstream(dir.path() / "setpoints.csv") << "time,setpoint_factor\n0,1.0\n";
    FmuPackage package(TCRL_COOLING_FMU);
    const std::string text = valve_map("file = \"setpoints.csv\"\n");
    CHECK_THROWS_WITH(parse_fmu_map(text, (dir.path() / "m.toml").string(), package.description()),
                      Contains("sets setpoint_factor, which the action sets"));
    std::ofstream(dir.path() / "setpoints.csv") << "time,T_zone_1\n0,1.0\n";
    CHECK_THROWS_WITH(parse_fmu_map(text, (dir.path() / "m.toml").string(), package.description()),
                      Contains("setpoints.csv:1") && Contains("not an input"));
  }
}
