// tcrl-env-replay: replays action sequences from exact initial states, for golden tests.
// stdin: one JSON object per line, {"initial_state": [...], "actions": [...]}.
// stdout: one JSON object per input line with the states, observations, rewards,
// terminated and truncated flags after each action, or {"error": "..."} for a bad line.
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "envs/environment.h"

namespace {

using nlohmann::json;
using tcrl::envs::EnvAction;
using tcrl::envs::Environment;

std::vector<double> numbers(const json& value, const std::string& what) {
  if (!value.is_array()) throw std::invalid_argument(what + " must be an array of numbers");
  std::vector<double> out;
  for (const json& v : value) {
    if (!v.is_number()) throw std::invalid_argument(what + " must hold only numbers, got " + v.dump());
    out.push_back(v.get<double>());
  }
  return out;
}

EnvAction parse_action(const json& a, const tcrl::envs::EnvSpec& spec, std::size_t index) {
  const std::string where = "actions[" + std::to_string(index) + "]";
  EnvAction action;
  if (spec.n_actions > 0) {
    if (!a.is_number_integer()) throw std::invalid_argument(where + " must be an integer action, got " + a.dump());
    action.discrete = a.get<int>();
  } else if (a.is_number()) {
    action.continuous = {a.get<double>()};
  } else {
    action.continuous = numbers(a, where);
  }
  return action;
}

json replay(Environment& env, const json& request) {
  if (!request.is_object()) throw std::invalid_argument("each line must be a JSON object");
  if (!request.contains("initial_state")) throw std::invalid_argument("missing \"initial_state\"");
  if (!request.contains("actions") || !request["actions"].is_array()) {
    throw std::invalid_argument("missing \"actions\" array");
  }
  env.set_state(numbers(request["initial_state"], "initial_state"));
  json states = json::array(), observations = json::array(), rewards = json::array(),
       terminated = json::array(), truncated = json::array();
  const json& actions = request["actions"];
  for (std::size_t i = 0; i < actions.size(); ++i) {
    const auto step = env.step(parse_action(actions[i], env.spec(), i));
    states.push_back(env.state());
    observations.push_back(step.obs);
    rewards.push_back(step.reward);
    terminated.push_back(step.terminated);
    truncated.push_back(step.truncated);
  }
  return {{"states", states}, {"observations", observations}, {"rewards", rewards},
          {"terminated", terminated}, {"truncated", truncated}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Replays action sequences on an environment from exact initial states.\n"
      "stdin: JSON lines {\"initial_state\": [...], \"actions\": [...]}\n"
      "stdout: one JSON line per input with states, observations, rewards, terminated and\n"
      "truncated after each action; a bad line gives {\"error\": \"...\"} and exit code 1.",
      "tcrl-env-replay"};
  std::string env_name;
  app.add_option("--env", env_name, "cartpole or pendulum")
      ->required()
      ->check(CLI::IsMember(tcrl::envs::environment_names()));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tcrl-env-replay: " << e.what() << " (see --help)\n";
    return 2;
  }

  auto env = tcrl::envs::make_environment(env_name);
  int line_number = 0;
  int n_errors = 0;
  for (std::string line; std::getline(std::cin, line);) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      std::cout << replay(*env, json::parse(line)).dump() << '\n';
    } catch (const std::exception& e) {
      ++n_errors;
      const std::string message = "line " + std::to_string(line_number) + ": " + e.what();
      std::cout << json{{"error", message}}.dump() << '\n';
      std::cerr << "tcrl-env-replay: " << message << '\n';
    }
  }
  return n_errors == 0 ? 0 : 1;
}
