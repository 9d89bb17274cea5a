// tcrl-bench-gradient-steps: gradient steps per second of each algorithm with its
// default nets, on a replay buffer of random transitions (no environment, no I/O).
// Prints one JSON line per algorithm with the median over --repeats timed runs, the FLOPs of
// one step and the fraction of this machine's measured single-core FMA peak they reach.
#include <chrono>
#include <random>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "agents/agent_factory.h"
#include "envs/environment.h"
#include "fma_peak.h"
#include "median.h"
#include "nn/gemm.h"
#include "step_flops.h"
#include "nn/rng.h"

namespace {

using namespace tcrl;

// The shapes of the benchmark task each algorithm runs on: cart-pole (discrete), pendulum
// (box), the cooling plant (hybrid).
agents::AgentSpec spec_of(const std::string& algo) {
  const agents::ActionKind kind = agents::find_algorithm(algo).first_kind();
  const char* env = kind == agents::ActionKind::discrete ? "cartpole" : kind == agents::ActionKind::box ? "pendulum" : "cooling";
  const envs::EnvSpec& task = envs::make_environment(env)->spec();
  return {algo, task.obs_dim, {task.n_actions, {task.low.begin(), task.low.end()}, {task.high.begin(), task.high.end()}}, {}, 1};
}

std::unique_ptr<agents::Agent> filled_agent(const std::string& algo, int transitions) {
  const agents::AgentSpec spec = spec_of(algo);
  const int obs_dim = spec.obs_dim;
  auto agent = agents::make_agent(spec);
  nn::Rng rng(2);
  std::uniform_real_distribution<float> u(-1, 1);
  const auto policy = agent->make_policy(3);  // never published into: the actions are random anyway
  agents::ActorSlot stream;
  std::vector<float> obs(obs_dim), next(obs_dim);
  for (int t = 0; t < transitions; ++t) {
    for (auto& v : obs) v = u(rng);
    for (auto& v : next) v = u(rng);
    const std::vector<double> raw(obs.begin(), obs.end());
    const agents::Action a = policy->act({.obs = raw, .explore = true, .env_steps = t}, stream);
    agent->observe({obs, a, u(rng), next, t % 200 == 199, false});
  }
  return agent;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Measures gradient steps per second of each algorithm's default nets.",
               "tcrl-bench-gradient-steps"};
  int steps = 5000;
  int repeats = 5;
  std::vector<std::string> algos;
  for (const agents::Algorithm& a : agents::algorithms()) {
    if (a.trains_nets) algos.push_back(a.name);
  }
  app.add_option("--steps", steps, "gradient steps per timed run")->check(CLI::Range(1, 10'000'000))->capture_default_str();
  app.add_option("--repeats", repeats, "timed runs; the median is reported")->check(CLI::Range(1, 1000))->capture_default_str();
  const std::vector<std::string> with_nets = algos;
  app.add_option("--algo", algos, "algorithms to measure (default: every one that trains nets)")
      ->check(CLI::IsMember(with_nets));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tcrl-bench-gradient-steps: " << e.what() << " (see --help)\n";
    return 2;
  }
  const double peak = tcrl::bench::measured_fma_peak_flops();
  for (const std::string& algo : algos) {
    auto agent = filled_agent(algo, 5000);
    for (int i = 0; i < 200; ++i) agent->train_step();  // warm caches
    std::vector<double> rates;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < steps; ++i) agent->train_step();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rates.push_back(steps / s);
    }
    const double rate = tcrl::bench::median(rates);
    const agents::AgentSpec spec = spec_of(algo);
    const int outputs = spec.action.has_discrete() ? spec.action.n : spec.action.continuous_dim();
    const std::optional<double> flops = tcrl::bench::step_flops(algo, spec.obs_dim, outputs);
    nlohmann::json line{{"algo", algo},
                        {"gradient_steps_per_s", rate},
                        {"us_per_step", 1e6 / rate},
                        {"repeats", repeats},
                        {"steps", steps},
                        {"matrix_backend", nn::matrix_backend()},
                        {"peak_gflops", peak / 1e9},
                        {"mflop_per_step", nullptr},
                        {"gflops", nullptr},
                        {"fraction_of_peak", nullptr}};
    if (flops) {
      line["mflop_per_step"] = *flops / 1e6;
      line["gflops"] = *flops * rate / 1e9;
      line["fraction_of_peak"] = *flops * rate / peak;
    }
    std::cout << line.dump() << std::endl;
  }
  return 0;
}
