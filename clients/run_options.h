// The flags every run loop shares (tcrl-train, and the env clients later), and the
// agent settings they yield (a JSON config file, then --set key=value on top).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "agents/settings.h"
#include "clients/run_report.h"
#include "envs/environment.h"
#include "envs/incumbent.h"

namespace tcrl::clients {

constexpr double kDefaultIdentifyPerturbation = 0.1;

struct RunOptions {
  std::string env = "cartpole";
  bool env_given = false;                   // --env was on the command line (--show-config lists its settings)
  std::string algo;                         // default: tc-dqn for cartpole, tc-ddpg for pendulum
  std::uint64_t seed = 0;
  std::int64_t steps = 0;                   // env steps; 0 = the env's default budget
  bool until_solved = false;
  bool json = false;
  int eval_episodes = 10;
  std::vector<std::string> set;             // key=value agent settings
  std::string config_file;                  // JSON object of agent settings
  std::optional<double> early_fall_reward;  // cart-pole: reward when the pole falls early
  bool quiet = false;                       // no progress line
  bool show_config = false;                 // print the algorithm's settings and exit
  std::string preset = "tcrl";              // presets.h: tcrl (the defaults) or paper
  std::optional<SolveRule> solve_rule;      // set by the preset; none: the env's usual rule
  bool step_rewards = false;                // each episode's JSON line lists its step rewards
  bool baseline = false;                    // run the env's rule-based controller, no learning
  std::string trace;                        // a CSV file of every greedy evaluation step; empty: none
  bool residual = false;                    // learn a correction to the incumbent (clients/residual.h)
  std::string guards_file;                  // env clients: a JSON file of guard rails sent at create (PROTOCOL.md)
  bool shadow = false;                      // the incumbent drives the plant; the session learns from it (clients/shadow.h)
  std::int64_t identify_steps = 0;          // the perturbed incumbent drives the first this many steps (clients/shadow.h)
  // How far: clients/shadow.h's Identification; unset, kDefaultIdentifyPerturbation.
  std::optional<double> identify_perturbation;
  std::vector<double> rule;                 // the tunable rule's parameters; empty: the simple baseline
  bool incumbent_candidate = false;         // mpc: every act also tells the planner the incumbent's action
  bool no_incumbent_candidate = false;      // not even where the preset would (the heat pump's mpc)
  int keep_best_every = 0;                  // tcrl-train: validate every this many training episodes; 0: never
  int validation_episodes = 5;              // greedy episodes of each validation
  // A client's own environment (tcrl-fmu's FMU), made afresh for each use; empty: the
  // bundled env named by env. Its settings (the map's ranges) lie beneath the config file.
  std::function<std::unique_ptr<envs::Environment>()> custom_environment;
  agents::Settings environment_settings;
  // The custom environment's incumbent controller, when it has one (tcrl-fmu's map).
  std::optional<envs::Incumbent> custom_incumbent;
};

// A new environment of the run: options.custom_environment's, or the bundled env named
// options.env.
std::unique_ptr<envs::Environment> make_environment(const RunOptions& options);

// The plant's incumbent controller of options: the tunable rule with options.rule, or the
// env's simple baseline. Throws std::invalid_argument for an env without one.
envs::Incumbent incumbent_of(const RunOptions& options);
// "rule" with options.rule, else "baseline": what a summary calls the incumbent.
std::string incumbent_name(const RunOptions& options);

// The --show-config text: every setting of options.algo with its value and help.
std::string config_listing(const RunOptions& options, const agents::Settings& settings);

// Adds the shared flags; with_env adds --env (the env clients have theirs fixed).
void add_run_flags(CLI::App& app, RunOptions& options, bool with_env);

// Fills defaults that depend on the env (algo, steps) and the preset's shaping and stop
// rule, and checks combinations; throws std::invalid_argument with a one-line message.
// With show_config, an algorithm that does not fit the env shows its settings for the env
// it fits.
void finish_run_options(RunOptions& options);

// The agent settings: the preset's, then the config file's fields, then each --set on
// top. Throws agents::ConfigError or std::runtime_error (unreadable or malformed file).
agents::Settings load_settings(const RunOptions& options);

}  // namespace tcrl::clients
