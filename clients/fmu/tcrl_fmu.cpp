// tcrl-fmu: any FMI 2.0 co-simulation FMU as an environment process of tcrl-server, tied to
// a session by a map file (clients/fmu/fmu_map.h, docs/FMU.md); --describe lists an FMU's
// variables and prints a starter map; --simulate runs it with no server. An FMU that
// crashes the process, ends it or hangs ends it with a status of its own and a message on
// stderr (clients/fmu/fmu_process_guard.h); the server and its sessions are not touched,
// and --session ID resumes the session.
#include <filesystem>
#include <iostream>
#include <memory>

#include "clients/env_client/env_client_main.h"
#include "clients/fmu/fmu_describe.h"
#include "clients/fmu/fmu_environment.h"
#include "clients/fmu/fmu_package.h"
#include "clients/fmu/fmu_process_guard.h"
#include "clients/fmu/fmu_simulate.h"

namespace {

using namespace tcrl;

// Prints the FMU's messages on stderr: warnings and worse, or all with --fmu-log all; at
// most kMaxPrinted, then one line says the rest are not shown.
fmu::FmuLogSink stderr_sink(bool all) {
  constexpr int kMaxPrinted = 200;
  auto printed = std::make_shared<int>(0);
  return [all, printed](fmi2Status status, const std::string& category, const std::string& message) {
    if (!all && status == fmi2OK) return;
    if (++*printed > kMaxPrinted) {
      if (*printed == kMaxPrinted + 1) std::cerr << "tcrl-fmu: further FMU messages are not shown\n";
      return;
    }
    std::cerr << "tcrl-fmu: FMU " << fmu::status_name(status) << (category.empty() ? "" : " [" + category + "]") << ": "
              << message << '\n';
  };
}

// The session settings the map implies: every observation scaled by its physical range;
// for a planning session (mpc), which takes observations as sent, the observed boundary
// inputs and [planner]'s exogenous signals as its exogenous ones, and [planner]'s reward
// terms, instead.
agents::Settings map_settings(const fmu::FmuMap& map, bool planning) {
  if (planning) {
    agents::Settings settings;
    std::vector<double> exogenous;
    for (const auto& e : fmu::exogenous_observations(map)) exogenous.push_back(e.observation);
    const std::pair<const char*, const std::vector<double>*> given[] = {
        {"exogenous", &exogenous},
        {"tariffs", &map.planner.tariffs},
        {"comfort_bands", &map.planner.comfort_bands},
        {"scheduled_comfort_bands", &map.planner.scheduled_comfort_bands}};
    for (const auto& [key, values] : given) {
      if (!values->empty()) settings[key] = *values;
    }
    return settings;
  }
  std::vector<double> low, high;
  for (const auto& o : map.observation) {
    low.push_back(o.low);
    high.push_back(o.high);
  }
  return {{"obs_scaling", std::string("range")}, {"obs_low", low}, {"obs_high", high}};
}

}  // namespace

int main(int argc, char** argv) {
  std::string fmu_path, map_path, fmu_log = "warnings";
  bool describe = false, run_simulation = false;
  fmu::SimulationPlan plan;
  std::string inputs, output;
  double stop_time = 0, step = 0;
  double max_unpacked_mb = static_cast<double>(fmu::kDefaultMaxUnpackedBytes >> 20), step_timeout = 300;
  std::shared_ptr<fmu::FmuPackage> package;
  std::unique_ptr<fmu::ProcessGuard> guard;
  clients::EnvClient client("fmu");
  client.about =
      "Runs an FMI 2.0 co-simulation FMU as an environment process of tcrl-server, tied to a\n"
      "session by a map file (docs/FMU.md): each step sets the action's inputs, steps the FMU\n"
      "one communication step and sends the observation and reward while the server learns.\n"
      "  tcrl-fmu --fmu plant.fmu --describe             its variables and a starter map\n"
      "  tcrl-fmu --fmu plant.fmu --simulate --output out.csv [--inputs in.csv]\n"
      "  tcrl-fmu --fmu plant.fmu --map plant.toml       learn through tcrl-server";
  client.footer =
      "Exit status: 0 done, 1 a run failed (server, FMU), 2 bad flags, FMU or map, 3 the FMU\n"
      "crashed the process or ended it, 4 an FMU call hung past --step-timeout (the server and its\n"
      "sessions are unaffected; --session resumes), 130/143 Ctrl-C/SIGTERM (the unpacked FMU is removed).";
  client.add_flags = [&](CLI::App& app) {
    app.add_option("--fmu", fmu_path, "the FMU (.fmu file, FMI 2.0 co-simulation)")->required();
    app.add_option("--map", map_path, "the map file (TOML) that ties the FMU's variables to the session");
    app.add_flag("--describe", describe, "print the FMU's variables and a starter map, then exit");
    app.add_flag("--simulate", run_simulation, "run the FMU with no server and write its outputs (--output)");
    app.add_option("--inputs", inputs, "--simulate: a CSV of inputs (time, then one column per input)")
        ->check(CLI::ExistingFile);
    app.add_option("--stop-time", stop_time, "--simulate: stop time (default: the FMU's DefaultExperiment)");
    app.add_option("--step", step, "--simulate: communication step (default: the FMU's DefaultExperiment)")
        ->check(CLI::PositiveNumber);
    app.add_option("--output", output, "--simulate: the CSV file of outputs to write");
    app.add_option("--fmu-log", fmu_log, "which FMU messages to print on stderr")
        ->check(CLI::IsMember({"warnings", "all"}))
        ->capture_default_str();
    app.add_option("--max-unpacked-mb", max_unpacked_mb,
                   "the most the FMU may unpack to (a bigger archive is refused before anything is written)")
        ->check(CLI::Range(1.0, 1e7))
        ->capture_default_str();
    app.add_option("--step-timeout", step_timeout,
                   "seconds one call into the FMU (a communication step, its initialisation) may run before "
                   "tcrl-fmu takes it for hung and ends with exit status 4; 0: wait for ever")
        ->check(CLI::Range(0.0, 1e7))
        ->capture_default_str();
  };
  client.prepare = [&](clients::RunOptions& options) -> std::optional<int> {
    if (describe) {  // the description only: nothing unpacked, no code loaded
      const fmu::ModelDescription description = fmu::read_description(fmu_path);
      std::cout << fmu::describe_variables(description) << "\n" << fmu::starter_map(description, fmu_path);
      return 0;
    }
    package = std::make_shared<fmu::FmuPackage>(fmu_path, static_cast<std::uint64_t>(max_unpacked_mb * (1 << 20)));
    const fmu::FmuLogSink sink = stderr_sink(fmu_log == "all");
    guard = std::make_unique<fmu::ProcessGuard>(package->unpacked_dir(), fmu_path, step_timeout);
    if (run_simulation) {
      if (output.empty()) throw std::invalid_argument("--simulate needs --output FILE.csv");
      if (!inputs.empty()) plan.inputs = inputs;
      if (stop_time != 0) plan.stop_time = stop_time;
      if (step != 0) plan.step = step;
      plan.output = output;
      const fmu::SimulationReport report = fmu::simulate(*package, plan, sink);
      std::cerr << "tcrl-fmu: " << report.steps << " steps of " << report.step << " to t = " << report.stop_time
                << (report.ended_by_model ? " (the FMU ended the simulation there)" : "")
                << "; wrote time and " << report.columns.size() << " outputs to " << output
                << (report.skipped.empty() ? "" : " (String outputs skipped: " + agents::join(report.skipped, ", ") + ")")
                << '\n';
      return 0;
    }
    if (map_path.empty()) throw std::invalid_argument("--map FILE.toml is needed to learn (or --describe, --simulate)");
    auto map = std::make_shared<fmu::FmuMap>(fmu::read_fmu_map(map_path, package->description()));
    options.env = "fmu-" + package->description().model_identifier;
    options.environment_settings = map_settings(*map, options.algo == "mpc");
    if (map->solved_mean_return) options.solve_rule = clients::SolveRule{10, *map->solved_mean_return, false};
    auto latest = std::make_shared<const fmu::FmuEnvironment*>(nullptr);
    options.custom_environment = [package, map, sink, latest, name = options.env] {
      return std::make_unique<fmu::FmuEnvironment>(package, map, name, sink, latest);
    };
    if (map->incumbent) {  // the map's formulas, on the FMU being run
      options.custom_incumbent = [latest](const std::vector<double>&) {
        if (*latest == nullptr) throw std::logic_error("the incumbent was asked before the FMU was reset");
        return (*latest)->incumbent_action();
      };
    }
    options.custom_environment()->reset(options.seed);  // a map the FMU cannot start with fails here, not mid-run
    return std::nullopt;
  };
  client.on_session = [&](const std::string& session) {
    if (guard) guard->set_session(session);
  };
  const int status = clients::env_client_main(argc, argv, client);
  if (guard) guard->done();
  return status;
}
