// The algorithm registry: every algorithm tcrl offers, by the name flags and the wire use,
// with the action space it needs, its factory, its config description and its memory
// estimate; the one place an algorithm's name is written. Adding an off-policy algorithm
// takes its config (config.h), its table of settings (config_fields), its agent (a head
// over agents/off_policy_agent.h, constructed as (algo, config, obs_dim, action, seed)) and
// one entry in agent_factory.cpp; a new kind of exploration or output rule also touches
// the policies and the export.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/config_fields.h"
#include "agents/settings.h"

namespace tcrl::agents {

struct AgentSpec {
  std::string algo;    // an Algorithm's name
  int obs_dim = 0;
  ActionSpace action;
  Settings settings;   // config overrides, validated against the algorithm's config
  std::uint64_t seed = 0;
};

struct Algorithm {
  std::string name;
  std::vector<ActionKind> kinds;  // the kinds of action space it acts in
  bool acts_in(ActionKind kind) const;
  // The first of its kinds: the one a tool that needs an example task picks.
  ActionKind first_kind() const { return kinds.front(); }
  // Builds the agent; throws ConfigError naming the field (obs_dim, action or a config field).
  std::function<std::unique_ptr<Agent>(const AgentSpec&)> make;
  // The effective config (defaults plus settings), field by field; throws ConfigError.
  std::function<std::vector<FieldDescription>(const Settings&)> describe;
  // About how many bytes make(spec) allocates; throws ConfigError like make.
  std::function<double(const AgentSpec&)> memory_bytes;
  // About how many FLOPs one gradient step of make(spec) takes; throws ConfigError like make.
  std::function<double(const AgentSpec&)> step_flops;
  // False for an agent that trains no nets (mpc: its "gradient steps" are model updates).
  bool trains_nets = true;
};

// Every algorithm, in the order hello and --help list them.
const std::vector<Algorithm>& algorithms();
// Throws ConfigError (field "algo") naming the known algorithms.
const Algorithm& find_algorithm(const std::string& name);
// The default algorithm for a kind of action space: the registry's first of that kind (its
// TC variant).
const Algorithm& default_algorithm(ActionKind kind);
std::vector<std::string> algorithm_names();

// The registry's entry for spec.algo, checked against spec.action's kind. Throws ConfigError
// naming the field (algo, obs_dim, action or a config field).
std::unique_ptr<Agent> make_agent(const AgentSpec& spec);

// About how many bytes make_agent(spec) will allocate (nets with their Adam moments and
// batch buffers, two policy copies, the full replay buffer), so a server can refuse a
// session before building it. Throws ConfigError like make_agent.
std::size_t estimated_memory_bytes(const AgentSpec& spec);
// About how many FLOPs one gradient step of make_agent(spec) takes (the matrix products of its
// passes; a rough figure, for telling a wide net's steps from a small one's before any runs).
// Throws ConfigError like make_agent.
double estimated_step_flops(const AgentSpec& spec);

// The algorithm's effective config (defaults plus settings), field by field.
// Throws ConfigError like make_agent.
std::vector<FieldDescription> describe_config(const std::string& algo, const Settings& settings);

}  // namespace tcrl::agents
