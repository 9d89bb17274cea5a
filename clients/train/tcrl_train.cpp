// tcrl-train: trains an agent on a bundled environment in one process, with no network,
// so learning can be timed apart from transport.
#include <iomanip>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "agents/settings.h"
#include "clients/presets.h"
#include "clients/progress_line.h"
#include "clients/run_options.h"
#include "clients/train/train_loop.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Trains TC-DQN, DQN, TC-DDPG, DDPG, a hybrid of both, or mpc (a learned plant model and\n"
      "a planner) on a bundled env (cart-pole, pendulum, the cooling and heating plants) in\n"
      "one process.\n"
      "Progress goes to stderr; with --json, one JSON line per episode and a final\n"
      "{\"summary\": {...}} line go to stdout.",
      "tcrl-train"};
  tcrl::clients::RunOptions options;
  tcrl::clients::add_run_flags(app, options, true);
  try {
    app.parse(argc, argv);
    tcrl::clients::finish_run_options(options);
    // The preset's --keep-best is applied here, not in finish_run_options: the env clients
    // share that, and validate through a server only when asked.
    if (app.count("--keep-best") == 0) {
      options.keep_best_every = tcrl::clients::preset(options.preset, options.env, options.algo).keep_best_every;
    }
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tcrl-train: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "tcrl-train: " << e.what() << '\n';
    return 2;
  }

  try {
    const auto settings = tcrl::clients::load_settings(options);
    if (options.show_config) {
      std::cout << tcrl::clients::config_listing(options, settings);
      return 0;
    }
    tcrl::clients::ProgressLine progress(std::cerr, !options.quiet);
    const auto summary =
        options.baseline
            ? tcrl::clients::run_baseline(options)
            : tcrl::clients::train(options, settings, [&](const nlohmann::json& episode, double steps_per_s) {
                if (options.json) std::cout << episode.dump() << '\n';
                progress.episode(episode["episode"].get<std::int64_t>(), episode["return"].get<double>(),
                                 episode["mean_10"].get<double>(), episode["step"].get<std::int64_t>(),
                                 steps_per_s);
              });
    std::ostringstream closing;
    closing << "done: " << summary["episodes"] << " episodes, " << summary["steps"] << " steps in "
            << std::fixed << std::setprecision(2) << summary["wall_s"].get<double>() << " s; "
            << (summary["solved"].get<bool>()
                    ? "solved at step " + summary["solved_at_step"].dump()
                    : std::string("not solved"))
            << "; last-10 mean " << std::setprecision(1) << summary["final_mean_return"].get<double>();
    if (const auto& kept = summary["kept_best"]; kept.is_object()) {
      closing << "; kept the policy of episode " << kept["episode"] << " (validation mean "
              << kept["validation_return"].get<double>() << ")";
    }
    if (!summary["eval_mean_return"].is_null()) {
      closing << "; greedy eval mean " << summary["eval_mean_return"].get<double>();
    }
    progress.finish(closing.str());
    if (options.json) {
      std::cout << nlohmann::json{{"summary", summary}}.dump() << std::endl;
    } else {
      for (const char* key : {"env", "algo", "seed", "steps", "episodes", "wall_s", "env_steps_per_s",
                              "updates", "solved", "solved_at_step", "gym_solved", "final_mean_return",
                              "eval_mean_return", "target_updates", "skipped_target_updates", "kept_best"}) {
        std::cout << std::setw(24) << std::left << key << summary[key].dump() << '\n';
      }
    }
  } catch (const tcrl::agents::ConfigError& e) {
    std::cerr << "tcrl-train: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tcrl-train: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
