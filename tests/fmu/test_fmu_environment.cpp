// The FMU as an environment: the cooling FMU through its map repeats tcrl-cooling's
// plant step for step; a failed step ends the episode as truncated and the next one runs
// on a new instance; --simulate writes what the FMU outputs.
#include <fstream>
#include <random>

#include <catch2/catch.hpp>

#include "clients/fmu/fmu_environment.h"
#include "clients/fmu/fmu_simulate.h"
#include "envs/environment.h"
#include "fmu_files.h"

using namespace tcrl;
using namespace tcrl::fmu;
using namespace tcrl::fmu::testing;
using Catch::Matchers::Contains;

namespace {

std::unique_ptr<FmuEnvironment> cooling_fmu_env() {
  auto package = std::make_shared<FmuPackage>(TCRL_COOLING_FMU);
  auto map = std::make_shared<FmuMap>(read_fmu_map(TCRL_COOLING_MAP, package->description()));
  return std::make_unique<FmuEnvironment>(package, map, "fmu-cooling_plant", nullptr);
}

struct Logged {
  std::vector<std::string> messages;
  FmuLogSink sink() {
    return [this](fmi2Status, const std::string&, const std::string& message) { messages.push_back(message); };
  }
};

// The faulty FMU (tests/fmu/faulty_fmu.cpp), packed in dir, failing as fault says at fault_step.
std::unique_ptr<FmuEnvironment> faulty_env(const ScratchDir& dir, int fault, int fault_step, Logged& logged,
                                           bool can_get_and_set_state = false) {
  auto package = std::make_shared<FmuPackage>(
      faulty_fmu(dir.path(), TCRL_FAULTY_FMU, {.can_get_and_set_state = can_get_and_set_state}));
  const std::string text = "step = 1.0\nepisode_steps = 10\nreward = \"-y*y\"\n"
                           "observation = [ { name = \"y\", range = [-10, 10] }, { name = \"steps\", range = [0, 10] },\n"
                           "  { name = \"inits\", range = [0, 100] } ]\n"
                           "[action]\ncontinuous = [ { name = \"u\", range = [-1, 1] } ]\n"
                           "[parameters]\nfault = " + std::to_string(fault) + "\nfault_step = " + std::to_string(fault_step) + "\n";
  auto map = std::make_shared<FmuMap>(parse_fmu_map(text, "faulty.toml", package->description()));
  return std::make_unique<FmuEnvironment>(package, map, "fmu-faulty", logged.sink());
}

}  // namespace

TEST_CASE("the cooling FMU through its map repeats tcrl-cooling's trajectory to 1e-9", "[fmu]") {
  auto fmu = cooling_fmu_env();
  auto plant = envs::make_environment("cooling");
  CHECK(fmu->spec().obs_dim == plant->spec().obs_dim);
  CHECK(fmu->spec().n_actions == plant->spec().n_actions);
  CHECK(fmu->spec().low == plant->spec().low);
  CHECK(fmu->spec().max_episode_steps == plant->spec().max_episode_steps);
  for (std::uint64_t seed : {1u, 7u, 12345u}) {
    std::mt19937_64 actions(seed);
    std::vector<double> a = fmu->reset(seed), b = plant->reset(seed);
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i] == Approx(b[i]).margin(1e-9));
    double worst = 0;
    for (int t = 0; t < 96; ++t) {
      envs::EnvAction action;
      action.discrete = static_cast<int>(actions() % 5);
      std::uniform_real_distribution<double> valve(-1.2, 1.2);  // beyond the range too: both clamp
      action.continuous = {valve(actions), valve(actions)};
      const envs::EnvStep x = fmu->step(action), y = plant->step(action);
      for (std::size_t i = 0; i < x.obs.size(); ++i) worst = std::max(worst, std::abs(x.obs[i] - y.obs[i]));
      worst = std::max(worst, std::abs(x.reward - y.reward));
      REQUIRE(x.truncated == y.truncated);
      REQUIRE(x.terminated == y.terminated);
    }
    CHECK(worst <= 1e-9);
    const auto fmu_totals = fmu->episode_totals(), plant_totals = plant->episode_totals();
    // the map sums energy, cost and violation per step; the plant reports the same day totals
    REQUIRE(fmu_totals.size() == 3);
    for (std::size_t i = 0; i < 3; ++i) CHECK(fmu_totals[i].second == Approx(plant_totals[i].second).epsilon(1e-12));
  }
}

TEST_CASE("the signals the cooling FMU makes itself are forecast as held at their present values", "[fmu]") {
  auto fmu = cooling_fmu_env();
  CHECK(fmu->spec().exogenous == envs::make_environment("cooling")->spec().exogenous);
  std::vector<double> obs = fmu->reset(2);
  for (int k = 0; k < 10; ++k) obs = fmu->step({.discrete = 2, .continuous = {0.0, 0.0}}).obs;
  const std::vector<double> rows = fmu->forecast();
  REQUIRE(rows.size() == 5u * (96 - 10));
  for (std::size_t r = 0; r < rows.size(); ++r) CHECK(rows[r] == obs[2 + r % 5]);
}

TEST_CASE("the map's incumbent formulas act as the cooling plant's simple baseline", "[fmu]") {
  auto fmu = cooling_fmu_env();
  std::vector<double> obs = fmu->reset(3);
  std::mt19937_64 actions(3);
  int checked = 0;
  for (int t = 0; t < 96; ++t) {
    const envs::EnvAction incumbent = fmu->incumbent_action();
    const envs::EnvAction expected = envs::variant_action("cooling", envs::cooling_baseline(obs));
    REQUIRE(incumbent.discrete == expected.discrete);
    REQUIRE(incumbent.continuous.size() == 2);
    CHECK(incumbent.continuous[0] == Approx(expected.continuous[0]).margin(1e-12));
    CHECK(incumbent.continuous[1] == Approx(expected.continuous[1]).margin(1e-12));
    ++checked;
    envs::EnvAction random;  // not the incumbent's: the plant wanders where the rule's branches differ
    random.discrete = static_cast<int>(actions() % 5);
    random.continuous = {std::uniform_real_distribution<double>(-1, 1)(actions), 0.5};
    obs = fmu->step(random).obs;
  }
  CHECK(checked == 96);
}

TEST_CASE("later episodes draw their seeds from the run's seed, reproducibly", "[fmu]") {
  auto one = cooling_fmu_env(), two = cooling_fmu_env();
  one->reset(5);
  two->reset(5);
  CHECK(one->episode_seed() == 5);
  const auto a = one->reset(), b = two->reset();
  CHECK(one->episode_seed() == two->episode_seed());
  CHECK(one->episode_seed() != 5);
  CHECK(a == b);
}

TEST_CASE("a step the FMU discards or fails ends the episode as truncated and the next runs on a new instance", "[fmu]") {
  for (const int fault : {1, 2}) {
    Logged logged;
    ScratchDir dir;
    auto env = faulty_env(dir, fault, 3, logged);
    env->reset(1);
    envs::EnvAction push;
    push.continuous = {0.5};
    CHECK_FALSE(env->step(push).truncated);
    CHECK_FALSE(env->step(push).truncated);
    const envs::EnvStep failed = env->step(push);
    CHECK(failed.truncated);
    CHECK_FALSE(failed.terminated);
    CHECK(failed.reward == 0.0);
    CHECK(env->faults() == 1);
    CHECK_THROWS_AS(env->step(push), std::logic_error);
    REQUIRE_FALSE(logged.messages.empty());
    const std::string said = fault == 1 ? "the solver did not converge" : "a table lookup went out of range";
    CHECK(std::any_of(logged.messages.begin(), logged.messages.end(),
                      [&](const std::string& m) { return m.find(said) != std::string::npos; }));
    // a new instance: y starts from 0 again, and the new episode's step 3 fails the same way
    const std::vector<double> start = env->reset();
    CHECK((start[0] == 0.0 && start[1] == 0.0));
    const std::vector<double> after = env->step(push).obs;
    CHECK((after[0] == 0.5 && after[1] == 1.0));
  }
}

TEST_CASE("an FMU that ends its own simulation ends the episode as terminated", "[fmu]") {
  Logged logged;
  ScratchDir dir;
  auto env = faulty_env(dir, 4, 2, logged);
  env->reset(1);
  envs::EnvAction push;
  push.continuous = {1.0};
  env->step(push);
  const envs::EnvStep last = env->step(push);
  CHECK(last.terminated);
  CHECK(std::vector<double>(last.obs.begin(), last.obs.begin() + 2) == std::vector<double>{2.0, 2.0});
  CHECK(last.reward == -4.0);
  CHECK(env->faults() == 0);
}

TEST_CASE("an FMU that can keep its state starts each episode from it instead of initialising again", "[fmu]") {
  for (const bool can : {false, true}) {
    Logged logged;
    ScratchDir dir;
    auto env = faulty_env(dir, 0, 0, logged, can);
    envs::EnvAction push;
    push.continuous = {1.0};
    const double inits_before = env->reset(1)[2];
    for (int episode = 0; episode < 3; ++episode) {
      for (int t = 0; t < 4; ++t) env->step(push);
      const std::vector<double> start = env->reset();
      CHECK(start[0] == 0.0);  // y back at its start either way
      CHECK(start[1] == 0.0);
      CHECK(start[2] - inits_before == (can ? 0.0 : episode + 1.0));  // initialised again only without the state
    }
  }
}

TEST_CASE("a simulation writes the outputs the FMU gives for the inputs of a CSV", "[fmu]") {
  ScratchDir dir;
  const auto inputs = dir.path() / "in.csv", output = dir.path() / "out.csv";
  std::ofstream(inputs) << "time,setpoint_factor,valve_1,valve_2\n0,1.05,-1,1\n1800,0.95,1,1\n";
  FmuPackage package(TCRL_COOLING_FMU);
  const SimulationReport report = simulate(package, {inputs, 3600.0, 900.0, output}, nullptr);
  CHECK(report.steps == 4);
  CHECK(report.columns.front() == "T_zone_1");
  // the same day on the plant: set-point 14 degC until 1800 s, then 6 degC (held); valve_1
  // interpolated from -1 to 1 over the first 1800 s
  envs::CoolingPlant plant;
  plant.reset(0);
  std::ifstream in(output);
  std::string line;
  std::getline(in, line);
  CHECK_THAT(line, Contains("time,T_zone_1,T_zone_2"));
  std::getline(in, line);  // t = 0
  for (int k = 0; k < 4; ++k) {
    envs::CoolingPlant::Action action;
    action.setpoint = k < 2 ? 4 : 0;
    action.valve = {k < 2 ? -1.0 + k : 1.0, 1.0};
    plant.step(action);
    REQUIRE(std::getline(in, line));
    const double t = std::stod(line.substr(0, line.find(','))), zone = std::stod(line.substr(line.find(',') + 1));
    CHECK(t == 900.0 * (k + 1));
    CHECK(zone == Approx(plant.state()[0]).margin(1e-12));
  }
  std::ofstream(inputs) << "time,valve_9\n0,1\n";
  CHECK_THROWS_WITH(simulate(package, {inputs, 3600.0, 900.0, output}, nullptr),
                    Contains("in.csv:1") && Contains("valve_9 names no variable") && Contains("valve_1"));
}
