// tcrl-fmu: any FMI 2.0 co-simulation FMU as an environment process of tcrl-server, tied to
// a session by a map file (clients/fmu/fmu_map.h, docs/FMU.md); --describe lists an FMU's
// variables and prints a starter map; --simulate runs it with no server. An FMU that
// crashes the process ends it with exit status 3 and a message on stderr; the server and
// its sessions are not touched, and --session ID resumes the session.
#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <unistd.h>
#include <vector>

#include "clients/env_client/env_client_main.h"
#include "clients/fmu/fmu_describe.h"
#include "clients/fmu/fmu_environment.h"
#include "clients/fmu/fmu_simulate.h"

namespace {

using namespace tcrl;

constexpr int kExitFmuCrashed = 3;

// What the crash handler writes: set before the FMU's code runs, so the handler only
// calls write() and _exit(), which are safe in a signal handler.
char crash_message[2048] = "tcrl-fmu: the FMU crashed this process\n";

void set_crash_message(const std::string& fmu, const std::string& session) {
  const std::string text = "\ntcrl-fmu: the FMU " + fmu +
                           " crashed this process (a fatal signal inside its code); exit status 3." +
                           (session.empty() ? std::string(" The server and its sessions are unaffected.\n")
                                            : " The server and session " + session +
                                                  " are unaffected: run tcrl-fmu again with --session " + session +
                                                  " to go on learning in it.\n");
  std::strncpy(crash_message, text.c_str(), sizeof crash_message - 1);
}

// The unpacked FMU's files, then its directories, deepest first, for the crash handler to
// remove with unlink() and rmdir() (safe in a signal handler) where no destructor will run.
std::vector<std::string>* unpacked_paths = nullptr;
std::vector<const char*>* unpacked_c_paths = nullptr;

void list_unpacked(const std::filesystem::path& dir) {
  unpacked_paths = new std::vector<std::string>();  // lives to the end of the process, as the handler may need it
  std::vector<std::string> dirs;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    (entry.is_directory() ? dirs : *unpacked_paths).push_back(entry.path().string());
  }
  std::sort(dirs.begin(), dirs.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  dirs.push_back(dir.string());
  unpacked_paths->insert(unpacked_paths->end(), dirs.begin(), dirs.end());
  unpacked_c_paths = new std::vector<const char*>();
  for (const auto& path : *unpacked_paths) unpacked_c_paths->push_back(path.c_str());
}

extern "C" void on_fatal_signal(int) {
  const ssize_t ignored = ::write(STDERR_FILENO, crash_message, std::strlen(crash_message));
  (void)ignored;
  if (unpacked_c_paths != nullptr) {
    for (const char* path : *unpacked_c_paths) {
      if (::unlink(path) != 0) ::rmdir(path);
    }
  }
  ::_exit(kExitFmuCrashed);
}

void catch_fmu_crashes() {
  struct sigaction action {};
  action.sa_handler = &on_fatal_signal;
  sigemptyset(&action.sa_mask);
  for (int signal : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::sigaction(signal, &action, nullptr);
}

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

// The session settings the map implies: every observation scaled by its physical range.
agents::Settings map_settings(const fmu::FmuMap& map) {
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
  std::shared_ptr<fmu::FmuPackage> package;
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
      "crashed the process (the server and its sessions are unaffected; --session resumes).";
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
  };
  client.prepare = [&](clients::RunOptions& options) -> std::optional<int> {
    package = std::make_shared<fmu::FmuPackage>(fmu_path);
    if (describe) {
      std::cout << fmu::describe_variables(package->description()) << "\n"
                << fmu::starter_map(package->description(), fmu_path);
      return 0;
    }
    const fmu::FmuLogSink sink = stderr_sink(fmu_log == "all");
    list_unpacked(package->unpacked_dir());
    catch_fmu_crashes();
    set_crash_message(fmu_path, "");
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
    options.environment_settings = map_settings(*map);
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
  client.on_session = [&](const std::string& session) { set_crash_message(fmu_path, session); };
  return clients::env_client_main(argc, argv, client);
}
