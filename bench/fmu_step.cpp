// tcrl-bench-fmu-step: what tcrl-fmu adds per step over an FMU's own fmi2DoStep. Times, in
// one process and interleaved over --repeats rounds: the bare fmi2DoStep of one instance
// (inputs set once); FmuEnvironment::step through the map (set the action's inputs, step,
// read the observation and the reward's variables, evaluate the reward; an episode reset
// every episode_steps); and, for the cooling FMU, the same plant in process
// (envs::make_environment("cooling")). Prints one JSON line of medians in ns per step.
#include <chrono>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "clients/fmu/fmu_environment.h"
#include "median.h"

namespace {

using namespace tcrl;
using Clock = std::chrono::steady_clock;

double ns_per_step(Clock::time_point start, long steps) {
  return std::chrono::duration<double, std::nano>(Clock::now() - start).count() / static_cast<double>(steps);
}

// The action of step t: every discrete choice in turn, continuous values sweeping their range.
envs::EnvAction action_at(const envs::EnvSpec& spec, long t) {
  envs::EnvAction action;
  if (spec.n_actions > 0) action.discrete = static_cast<int>(t % spec.n_actions);
  for (std::size_t i = 0; i < spec.low.size(); ++i) {
    const double phase = static_cast<double>((t + 7 * static_cast<long>(i)) % 17) / 16.0;
    action.continuous.push_back(spec.low[i] + phase * (spec.high[i] - spec.low[i]));
  }
  return action;
}

double run_env(envs::Environment& env, long steps) {
  env.reset(1);
  const auto start = Clock::now();
  for (long t = 0; t < steps; ++t) {
    const envs::EnvStep r = env.step(action_at(env.spec(), t));
    if (r.terminated || r.truncated) env.reset();
  }
  return ns_per_step(start, steps);
}

double run_bare_do_step(fmu::FmuPackage& package, const fmu::FmuMap& map, long steps) {
  auto instance = package.instantiate(nullptr);
  instance->setup_experiment(map.start_time, std::nullopt);
  instance->enter_initialization_mode();
  instance->exit_initialization_mode();
  if (map.discrete) instance->set(*map.discrete->variable, map.discrete->values.front());
  for (const auto& input : map.continuous) instance->set(*input.variable, input.low);
  double time = map.start_time;
  const auto start = Clock::now();
  for (long t = 0; t < steps; ++t) {
    if (instance->do_step(time, map.step) != fmi2OK) throw std::runtime_error("fmi2DoStep failed");
    time += map.step;
  }
  return ns_per_step(start, steps);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"What tcrl-fmu adds per step over an FMU's own fmi2DoStep (median ns per step).", "tcrl-bench-fmu-step"};
  std::string fmu_path, map_path;
  long steps = 96'000;
  int repeats = 7;
  bool cooling = false;
  app.add_option("--fmu", fmu_path, "the FMU")->required()->check(CLI::ExistingFile);
  app.add_option("--map", map_path, "its map file")->required()->check(CLI::ExistingFile);
  app.add_option("--steps", steps, "steps per timed run")->check(CLI::Range(1L, 100'000'000L))->capture_default_str();
  app.add_option("--repeats", repeats, "timed rounds")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_flag("--cooling", cooling, "also time the cooling plant in process (the FMU is the cooling FMU)");
  CLI11_PARSE(app, argc, argv);
  try {
    auto package = std::make_shared<fmu::FmuPackage>(fmu_path);
    auto map = std::make_shared<fmu::FmuMap>(fmu::read_fmu_map(map_path, package->description()));
    fmu::FmuEnvironment env(package, map, "fmu", nullptr);
    auto plant = envs::make_environment("cooling");
    std::vector<double> bare, through_map, in_process;
    for (int r = 0; r < repeats; ++r) {
      bare.push_back(run_bare_do_step(*package, *map, steps));
      through_map.push_back(run_env(env, steps));
      if (cooling) in_process.push_back(run_env(*plant, steps));
    }
    nlohmann::json line = {{"steps", steps},
                           {"repeats", repeats},
                           {"do_step_ns", bench::median(bare)},
                           {"fmu_env_step_ns", bench::median(through_map)},
                           {"added_ns", bench::median(through_map) - bench::median(bare)}};
    if (cooling) line["cooling_in_process_ns"] = bench::median(in_process);
    std::cout << line.dump() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "tcrl-bench-fmu-step: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
