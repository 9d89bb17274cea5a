#include "agents/agent_factory.h"

#include <algorithm>

#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"
#include "agents/hybrid_agent.h"
#include "agents/mpc_agent.h"
#include "agents/scaled_feed.h"

namespace tcrl::agents {
namespace {

template <class Config>
Config configured(const std::string& algo, const Settings& settings) {
  Config config;
  apply_settings(config, settings, algo);
  return config;
}

// The env steps a session's input warm-up (agents/scaled_feed.h) lasts: learning_starts.
template <class Config>
int warmup_steps(const Config& config) {
  if constexpr (requires { config.discrete; }) {
    return std::min(config.discrete.learning_starts, config.continuous.learning_starts);
  } else {
    return config.learning_starts;
  }
}

template <class AgentT, class Config>
Algorithm entry(const std::string& name, std::vector<ActionKind> kinds, bool trains_nets = true) {
  return {name, std::move(kinds),
          [name](const AgentSpec& spec) {
            return std::make_unique<AgentT>(name, configured<Config>(name, spec.settings), spec.obs_dim, spec.action,
                                            spec.seed);
          },
          [name](const Settings& settings) { return describe(configured<Config>(name, settings)); },
          [name](const AgentSpec& spec) {
            const Config config = configured<Config>(name, spec.settings);
            return AgentT::memory_bytes(config, spec.obs_dim, spec.action) +
                   ScaledFeed::memory_bytes(spec.obs_dim, spec.action.continuous_dim(), warmup_steps(config));
          },
          [name](const AgentSpec& spec) {
            return AgentT::step_flops(configured<Config>(name, spec.settings), spec.obs_dim, spec.action);
          },
          trains_nets};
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

// The registry entry for spec, checked against the kind of spec.action.
const Algorithm& checked(const AgentSpec& spec) {
  const Algorithm& algorithm = find_algorithm(spec.algo);
  if (!spec.action.has_discrete() && spec.action.low.empty()) {
    throw ConfigError("action", spec.algo + " needs " + kind_text(algorithm.first_kind()) + ", got an empty one");
  }
  if (const ActionKind got = spec.action.kind(); !algorithm.acts_in(got)) {
    std::vector<std::string> fitting;
    for (const Algorithm& a : algorithms()) {
      if (a.acts_in(got)) fitting.push_back(a.name);
    }
    throw ConfigError("action", spec.algo + " needs " + kind_text(algorithm.first_kind()) + ", got " + kind_text(got) +
                                    " (for which: " + join(fitting, ", ") + ")");
  }
  return algorithm;
}

}  // namespace

bool Algorithm::acts_in(ActionKind kind) const { return std::find(kinds.begin(), kinds.end(), kind) != kinds.end(); }

const std::vector<Algorithm>& algorithms() {
  static const std::vector<Algorithm> table = {
      entry<DqnAgent, TcDqnConfig>("tc-dqn", {ActionKind::discrete}),
      entry<DqnAgent, DqnConfig>("dqn", {ActionKind::discrete}),
      entry<DdpgAgent, TcDdpgConfig>("tc-ddpg", {ActionKind::box}),
      entry<DdpgAgent, DdpgConfig>("ddpg", {ActionKind::box}),
      entry<HybridAgent, TcHybridConfig>("tc-hybrid", {ActionKind::hybrid}),
      entry<HybridAgent, HybridConfig>("hybrid", {ActionKind::hybrid}),
      entry<MpcAgent, MpcConfig>("mpc", {ActionKind::hybrid, ActionKind::discrete, ActionKind::box}, /*trains_nets=*/false),
  };
  return table;
}

const Algorithm& default_algorithm(ActionKind kind) {
  for (const Algorithm& a : algorithms()) {
    if (a.acts_in(kind)) return a;
  }
  throw std::logic_error("no algorithm acts in this kind of action space");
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

double estimated_step_flops(const AgentSpec& spec) { return checked(spec).step_flops(spec); }

std::vector<FieldDescription> describe_config(const std::string& algo, const Settings& settings) {
  return find_algorithm(algo).describe(settings);
}

}  // namespace tcrl::agents
