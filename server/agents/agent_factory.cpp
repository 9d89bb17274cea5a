#include "agents/agent_factory.h"

#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"
#include "agents/hybrid_agent.h"

namespace tcrl::agents {
namespace {

template <class Config>
Config configured(const std::string& algo, const Settings& settings) {
  Config config;
  apply_settings(config, settings, algo);
  return config;
}

template <class Config>
Algorithm dqn_entry(const std::string& name) {
  return {name, ActionKind::discrete,
          [name](const AgentSpec& spec) {
            return std::make_unique<DqnAgent>(configured<Config>(name, spec.settings), spec.obs_dim, spec.action.n,
                                              spec.seed);
          },
          [name](const Settings& settings) { return describe(configured<Config>(name, settings)); },
          [name](const AgentSpec& spec) {
            return DqnAgent::memory_bytes(configured<Config>(name, spec.settings), spec.obs_dim, spec.action.n);
          }};
}

template <class Config>
Algorithm ddpg_entry(const std::string& name) {
  return {name, ActionKind::box,
          [name](const AgentSpec& spec) {
            return std::make_unique<DdpgAgent>(configured<Config>(name, spec.settings), spec.obs_dim, spec.action,
                                               spec.seed);
          },
          [name](const Settings& settings) { return describe(configured<Config>(name, settings)); },
          [name](const AgentSpec& spec) {
            return DdpgAgent::memory_bytes(configured<Config>(name, spec.settings), spec.obs_dim, spec.action);
          }};
}

template <class Config>
Algorithm hybrid_entry(const std::string& name) {
  return {name, ActionKind::hybrid,
          [name](const AgentSpec& spec) {
            return std::make_unique<HybridAgent>(configured<Config>(name, spec.settings), spec.obs_dim, spec.action,
                                                 spec.seed);
          },
          [name](const Settings& settings) { return describe(configured<Config>(name, settings)); },
          [name](const AgentSpec& spec) {
            return HybridAgent::memory_bytes(configured<Config>(name, spec.settings), spec.obs_dim, spec.action);
          }};
}

const char* kind_text(ActionKind kind) {
  switch (kind) {
    case ActionKind::discrete:
      return "a discrete action space {n}";
    case ActionKind::box:
      return "a box action space {low, high}";
    case ActionKind::hybrid:
      break;
  }
  return "a hybrid action space {n, low, high}";
}

ActionKind kind_of(const ActionSpace& space) {
  if (space.has_discrete() && !space.low.empty()) return ActionKind::hybrid;
  return space.has_discrete() ? ActionKind::discrete : ActionKind::box;
}

// The registry entry for spec, checked against the kind of spec.action.
const Algorithm& checked(const AgentSpec& spec) {
  const Algorithm& algorithm = find_algorithm(spec.algo);
  if (!spec.action.has_discrete() && spec.action.low.empty()) {
    throw ConfigError("action", spec.algo + " needs " + kind_text(algorithm.action) + ", got an empty one");
  }
  if (const ActionKind got = kind_of(spec.action); got != algorithm.action) {
    std::vector<std::string> fitting;
    for (const Algorithm& a : algorithms()) {
      if (a.action == got) fitting.push_back(a.name);
    }
    throw ConfigError("action", spec.algo + " needs " + kind_text(algorithm.action) + ", got " + kind_text(got) +
                                    " (for which: " + join(fitting, ", ") + ")");
  }
  return algorithm;
}

}  // namespace

const std::vector<Algorithm>& algorithms() {
  static const std::vector<Algorithm> table = {
      dqn_entry<TcDqnConfig>("tc-dqn"),
      dqn_entry<DqnConfig>("dqn"),
      ddpg_entry<TcDdpgConfig>("tc-ddpg"),
      ddpg_entry<DdpgConfig>("ddpg"),
      hybrid_entry<TcHybridConfig>("tc-hybrid"),
      hybrid_entry<HybridConfig>("hybrid"),
  };
  return table;
}

std::vector<std::string> algorithm_names() {
  std::vector<std::string> names;
  for (const Algorithm& a : algorithms()) names.push_back(a.name);
  return names;
}

const Algorithm& find_algorithm(const std::string& name) {
  for (const Algorithm& a : algorithms()) {
    if (a.name == name) return a;
  }
  throw ConfigError("algo", "algo \"" + name + "\" is unknown: expected one of " + join(algorithm_names(), ", "));
}

std::unique_ptr<Agent> make_agent(const AgentSpec& spec) { return checked(spec).make(spec); }

std::size_t estimated_memory_bytes(const AgentSpec& spec) {
  return static_cast<std::size_t>(checked(spec).memory_bytes(spec));
}

std::vector<FieldDescription> describe_config(const std::string& algo, const Settings& settings) {
  return find_algorithm(algo).describe(settings);
}

}  // namespace tcrl::agents
