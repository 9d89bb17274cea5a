#include "clients/run_options.h"

#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "agents/agent_factory.h"
#include "agents/settings_schema.h"
#include "envs/environment.h"
#include "clients/presets.h"
#include "clients/residual_space.h"

namespace tcrl::clients {
namespace {

agents::SettingValue from_json(const std::string& key, const nlohmann::json& v) {
  if (v.is_boolean()) return v.get<bool>();
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    std::vector<double> numbers;
    for (const auto& x : v) {
      if (!x.is_number()) break;
      numbers.push_back(x.get<double>());
    }
    if (numbers.size() == v.size()) return numbers;
  }
  throw agents::ConfigError(key, key + " = " + v.dump() +
                                     " has an unsupported type: expected a boolean, number, "
                                     "string or list of numbers");
}

}  // namespace

void add_run_flags(CLI::App& app, RunOptions& o, bool with_env) {
  if (with_env) {
    app.add_option("--env", o.env, "environment")
        ->check(CLI::IsMember(envs::environment_names()))
        ->capture_default_str()
        ->each([&o](const std::string&) { o.env_given = true; });
  }
  app.add_option("--algo", o.algo, "algorithm (default: the one for the env's action: tc-dqn for a discrete choice, tc-ddpg for continuous settings, tc-hybrid for both)")
      ->check(CLI::IsMember(agents::algorithm_names()));
  app.add_option("--seed", o.seed, "seed of the agent and the environment")->capture_default_str();
  app.add_option("--steps", o.steps, "env step budget (default: 50000 cartpole, 20000 pendulum)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1'000'000'000'000}));
  app.add_flag("--until-solved", o.until_solved, "stop as soon as the solve rule is met");
  app.add_flag("--json", o.json, "per-episode JSON lines and a summary line on stdout");
  app.add_option("--eval-episodes", o.eval_episodes, "greedy episodes after training")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--keep-best,--eval-every", o.keep_best_every,
                 "every N training episodes (and once after the last), run the greedy policy on "
                 "--validation-episodes validation episodes, the same ones each time and none of the "
                 "evaluation's; the evaluation then acts with the policy of the best validation mean "
                 "(the summary's kept_best says which); through a server, the session keeps it from "
                 "these evaluation rounds (stats, export --best, configure rollback); 0: never. Default: "
                 "tcrl-train takes the preset's (building-15min: 20, the others: 0), the env clients 0")
      ->check(CLI::Range(0, 1'000'000));
  app.add_option("--validation-episodes", o.validation_episodes, "greedy episodes of each --keep-best validation")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--set", o.set, "agent setting key=value (repeatable; --show-config lists the keys)");
  app.add_option("--config", o.config_file, "JSON file of agent settings ({\"lr\": 0.001, ...})")
      ->check(CLI::ExistingFile);
  app.add_option("--early-fall-reward", o.early_fall_reward,
                 "cart-pole: reward the agent sees when the pole falls before 500 steps "
                 "(the paper uses -100); reported returns stay the env's own");
  app.add_option("--preset", o.preset,
                 "tcrl: tcrl's defaults; paper: the paper's cart-pole settings from its reference code "
                 "(24-24 nets, copy at episode ends, epsilon x0.999 per step, -100 on an early fall, "
                 "stop at a last-10 mean of 490 or more), and OU noise on pendulum; building-15min: the "
                 "server's preset for 15-minute plants, the plant's raw signals without declared ranges")
      ->check(CLI::IsMember(preset_names()))
      ->capture_default_str();
  app.add_flag("--baseline", o.baseline,
               "run the plant's incumbent controller (the rule of --rule, else the env's simple rule-based "
               "baseline) on the evaluation episodes' seeds instead of learning (cooling and heating envs; "
               "envs/COOLING.md, envs/HEATING.md)");
  app.add_flag("--residual", o.residual,
               "learn a correction to the plant's incumbent controller (the rule of --rule, else the simple "
               "baseline): the agent sees the incumbent's action and moves it, a discrete choice by one step "
               "either way and a continuous action by up to half its range (cooling and heating envs; "
               "docs/ALGORITHMS.md, \"Residual learning\")");
  app.add_option("--identify", o.identify_steps,
                 "safe identification: for the first STEPS training steps the plant's incumbent controller (the "
                 "rule of --rule, else the simple baseline), slightly perturbed, drives the plant and the session "
                 "learns from its actions (sent as applied_action); then the session acts. Meant for mpc, whose "
                 "model learns the plant from those steps without the comfort cost of random actions "
                 "(docs/ALGORITHMS.md, \"Model-predictive control with a learned model\")")
      ->type_name("STEPS")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 40));
  app.add_option("--identify-perturbation", o.identify_perturbation,
                 "with --identify: each step, the probability that the incumbent's discrete choice moves one "
                 "step up or down, and the half-width of the uniform noise added to its continuous actions, as a "
                 "fraction of their range (default " + agents::number_text(kDefaultIdentifyPerturbation) + ")")
      ->type_name("P")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--rule", o.rule,
                 "the plant's tunable rule, its nine parameters comma-separated in the order of "
                 "envs/cooling_rule.h or envs/heating_rule.h: the incumbent of --residual, --baseline, --shadow, "
                 "--identify and --incumbent-candidate")
      ->delimiter(',');
  app.add_flag("--incumbent-candidate", o.incumbent_candidate,
               "mpc: every act also gives the planner the plant's incumbent controller's action (the rule of "
               "--rule, else the simple baseline, or an FMU map's [incumbent]; sent as incumbent_action), which it "
               "rolls out among its candidates, so its plan is never worse, by the model, than holding it. Default: "
               "on for mpc on the heat pump (heating envs), off elsewhere");
  app.add_flag("--no-incumbent-candidate", o.no_incumbent_candidate,
               "mpc on the heat pump: plan without the incumbent's action");
  app.add_flag("--step-rewards", o.step_rewards, "with --json, each episode line lists its step rewards");
  app.add_option("--trace", o.trace,
                 "write every step of the greedy evaluation episodes to this CSV file (episode, step, the "
                 "observation, the action, the reward): what the learned controller, or --baseline, does");
  app.add_flag("--quiet", o.quiet, "no progress line on stderr");
  app.add_flag("--show-config", o.show_config,
               "print every setting of --algo with its value, meaning and range, then exit");
}

void finish_run_options(RunOptions& o) {
  // Without --env, any env of the algorithm's kind lists its settings; with it, that env's
  // (a plant's own mpc settings among them).
  if (o.show_config && !o.algo.empty() && !o.env_given) {
    const agents::ActionKind kind = agents::find_algorithm(o.algo).first_kind();
    o.env = kind == agents::ActionKind::discrete ? "cartpole" : kind == agents::ActionKind::box ? "pendulum" : "cooling";
  }
  const envs::EnvSpec spec = make_environment(o)->spec();
  const agents::ActionKind env_kind =
      agents::ActionSpace{spec.n_actions, {spec.low.begin(), spec.low.end()}, {spec.high.begin(), spec.high.end()}}.kind();
  if (o.algo.empty()) o.algo = agents::default_algorithm(env_kind).name;
  const agents::Algorithm& algorithm = agents::find_algorithm(o.algo);
  if (o.steps == 0) o.steps = o.env == "cartpole" ? 50000 : 20000;
  const Preset chosen = preset(o.preset, o.env, o.algo);
  if (!o.early_fall_reward) o.early_fall_reward = chosen.early_fall_reward;
  if (chosen.solve_rule) o.solve_rule = chosen.solve_rule;  // else a client's own (tcrl-fmu's map), or the env's
  if (!algorithm.acts_in(env_kind)) {
    std::vector<std::string> fitting;
    for (const auto& a : agents::algorithms()) {
      if (a.acts_in(env_kind)) fitting.push_back(a.name);
    }
    throw std::invalid_argument("--algo " + o.algo + " does not fit --env " + o.env + ": " + o.env + " needs " +
                                agents::join(fitting, " or "));
  }
  if (o.early_fall_reward && o.env != "cartpole") {
    throw std::invalid_argument("--early-fall-reward applies to cartpole only");
  }
  if (o.shadow && (o.residual || o.baseline)) {
    throw std::invalid_argument("--shadow learns from the incumbent's actions; it goes with neither --residual nor --baseline");
  }
  if (o.residual && o.baseline) {
    throw std::invalid_argument("--residual learns on top of the incumbent and --baseline runs it alone: choose one");
  }
  if (o.identify_steps > 0 && (o.shadow || o.residual || o.baseline)) {
    throw std::invalid_argument("--identify hands the plant from the incumbent to the session; it goes with none of "
                                "--shadow, --residual and --baseline");
  }
  if (o.identify_perturbation && o.identify_steps == 0) {
    throw std::invalid_argument("--identify-perturbation says how far --identify perturbs the incumbent, and "
                                "--identify is not given");
  }
  if (o.incumbent_candidate && o.no_incumbent_candidate) {
    throw std::invalid_argument("--incumbent-candidate and --no-incumbent-candidate: choose one");
  }
  if (!o.incumbent_candidate && !o.no_incumbent_candidate && chosen.incumbent_candidate && !o.custom_environment &&
      !o.residual && !o.baseline) {
    o.incumbent_candidate = true;  // the preset's
  }
  if (o.incumbent_candidate && o.algo != "mpc") {
    throw std::invalid_argument("--incumbent-candidate gives a planner the incumbent's action to weigh; --algo " +
                                o.algo + " does not plan (use --algo mpc)");
  }
  if (o.incumbent_candidate && (o.residual || o.baseline)) {
    throw std::invalid_argument("--incumbent-candidate goes with neither --residual nor --baseline");
  }
  const bool incumbent_acts = o.residual || o.baseline || o.shadow || o.identify_steps > 0 || o.incumbent_candidate;
  if (!o.rule.empty() && !incumbent_acts) {
    throw std::invalid_argument("--rule sets the incumbent of --residual, --baseline, --shadow, --identify or "
                                "--incumbent-candidate, and none is given");
  }
  // an env without an incumbent, or a bad rule, is named here (--show-config lists settings only)
  if (incumbent_acts && !o.show_config) incumbent_of(o);
  if (!o.trace.empty() && o.eval_episodes == 0) {
    throw std::invalid_argument("--trace records the greedy evaluation episodes, and --eval-episodes is 0");
  }
}

std::unique_ptr<envs::Environment> make_environment(const RunOptions& o) {
  return o.custom_environment ? o.custom_environment() : envs::make_environment(o.env);
}

envs::Incumbent incumbent_of(const RunOptions& o) {
  if (o.custom_environment) {
    if (!o.custom_incumbent) throw std::invalid_argument(o.env + " has no incumbent controller: give one in its map ([incumbent])");
    if (!o.rule.empty()) throw std::invalid_argument("--rule sets a bundled plant's tuned rule; " + o.env + "'s incumbent is its map's");
    return *o.custom_incumbent;
  }
  return envs::make_incumbent(o.env, o.rule.empty() ? std::nullopt : std::optional<std::vector<double>>(o.rule));
}

std::string incumbent_name(const RunOptions& o) { return o.rule.empty() ? "baseline" : "rule"; }

std::string config_listing(const RunOptions& o, const agents::Settings& settings) {
  std::string text = "settings of " + o.algo + (o.preset == "tcrl" ? "" : " with preset " + o.preset) +
                     " (--set key=value; docs/ALGORITHMS.md says what each does and why its default is what it is):\n";
  for (const auto& field : agents::describe_config(o.algo, settings)) {
    text += "  " + field.name + " = " + field.value + "\n      " + field.help + "\n";
  }
  return text;
}

// The behaviour-cloning weight --shadow gives a session unless the settings say otherwise:
// chosen on the cooling plant's training seeds, where it made the shadow-trained policy
// reproduce the incumbent (bench/RESULTS.md, "Shadow mode").
constexpr double kShadowCloningWeight = 100.0;

agents::Settings load_settings(const RunOptions& o) {
  agents::Settings settings = preset(o.preset, o.env, o.algo).settings;
  // Learning from the incumbent's actions alone: nets clone them (bench/RESULTS.md, "Shadow
  // mode"); a plant model (mpc) learns from them as from any transition.
  if (o.shadow && agents::find_algorithm(o.algo).trains_nets) {
    const bool hybrid = o.algo == "tc-hybrid" || o.algo == "hybrid";
    for (const char* key : hybrid ? std::vector<const char*>{"dqn_bc_weight", "ddpg_bc_weight"}
                                  : std::vector<const char*>{"bc_weight"}) {
      settings[key] = kShadowCloningWeight;
    }
  }
  for (const auto& [key, value] : o.environment_settings) settings[key] = value;
  if (!o.config_file.empty()) {
    std::ifstream in(o.config_file);
    if (!in) throw std::runtime_error("cannot read config file " + o.config_file);
    nlohmann::json file;
    try {
      file = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error("config file " + o.config_file + " is not valid JSON: " + e.what());
    }
    if (!file.is_object()) {
      throw std::runtime_error("config file " + o.config_file + " must hold a JSON object");
    }
    for (const auto& [key, value] : file.items()) settings[key] = from_json(key, value);
  }
  for (const std::string& kv : o.set) {
    auto [key, value] = agents::parse_setting(kv);
    settings[key] = value;
  }
  if (o.residual) return ResidualSpace(make_environment(o)->spec()).with_incumbent_ranges(std::move(settings));
  return settings;
}

}  // namespace tcrl::clients
