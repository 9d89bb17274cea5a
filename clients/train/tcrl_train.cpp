// tcrl-train: trains an agent on a bundled environment in one process, with no network,
// so learning can be timed apart from transport.
#include <iostream>

#include <CLI/CLI.hpp>

#include "agents/settings.h"
#include "progress_line.h"
#include "run_options.h"
#include "train/train_loop.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Trains TC-DQN, DQN, TC-DDPG or DDPG on cart-pole or pendulum in one process.\n"
      "Progress goes to stderr; with --json, one JSON line per episode and a final\n"
      "{\"summary\": {...}} line go to stdout.",
      "tcrl-train"};
  tcrl::clients::RunOptions options;
  tcrl::clients::add_run_flags(app, options, true);
  try {
    app.parse(argc, argv);
    tcrl::clients::finish_run_options(options);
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
    tcrl::clients::ProgressLine progress(std::cerr, !options.quiet);
    const auto summary = tcrl::clients::train(
        options, settings, [&](const nlohmann::json& episode, double steps_per_s) {
          if (options.json) std::cout << episode.dump() << '\n';
          progress.episode(episode["episode"].get<std::int64_t>(), episode["return"].get<double>(),
                           episode["mean_10"].get<double>(), episode["step"].get<std::int64_t>(),
                           steps_per_s);
        });
    progress.finish();
    if (options.json) {
      std::cout << nlohmann::json{{"summary", summary}}.dump() << std::endl;
    } else {
      std::cout << "env " << summary["env"].get<std::string>() << "  algo "
                << summary["algo"].get<std::string>() << "  steps " << summary["steps"]
                << "  episodes " << summary["episodes"] << "  wall_s " << summary["wall_s"]
                << "\nsolved " << summary["solved"] << " at step " << summary["solved_at_step"]
                << "  (Gymnasium rule: " << summary["gym_solved"] << ")"
                << "\nfinal_mean_return " << summary["final_mean_return"]
                << "  eval_mean_return " << summary["eval_mean_return"] << "\n";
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
