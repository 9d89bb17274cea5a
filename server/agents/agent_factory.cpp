#include "agents/agent_factory.h"

#include "agents/config_fields.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"

namespace tcrl::agents {
namespace {

[[noreturn]] void unknown_algo(const std::string& algo) {
  throw ConfigError("algo", "algo \"" + algo + "\" is unknown: expected one of " +
                               join(algorithm_names(), ", "));
}

template <class Config>
Config configured(const std::string& algo, const Settings& settings) {
  Config config;
  apply_settings(config, settings, algo);
  return config;
}

}  // namespace

const std::vector<std::string>& algorithm_names() {
  static const std::vector<std::string> names = {"tc-dqn", "dqn", "tc-ddpg", "ddpg"};
  return names;
}

std::unique_ptr<Agent> make_agent(const AgentSpec& spec) {
  const auto& s = spec.settings;
  if (spec.algo == "dqn" || spec.algo == "tc-dqn") {
    if (!spec.action.low.empty()) {
      throw ConfigError("action", spec.algo + " needs a discrete action space {n}, got a box");
    }
    if (spec.algo == "dqn") {
      return std::make_unique<DqnAgent>(configured<DqnConfig>(spec.algo, s), spec.obs_dim,
                                        spec.action.n, spec.seed);
    }
    return std::make_unique<DqnAgent>(configured<TcDqnConfig>(spec.algo, s), spec.obs_dim,
                                      spec.action.n, spec.seed);
  }
  if (spec.algo == "ddpg") {
    return std::make_unique<DdpgAgent>(configured<DdpgConfig>(spec.algo, s), spec.obs_dim,
                                       spec.action, spec.seed);
  }
  if (spec.algo == "tc-ddpg") {
    return std::make_unique<DdpgAgent>(configured<TcDdpgConfig>(spec.algo, s), spec.obs_dim,
                                       spec.action, spec.seed);
  }
  unknown_algo(spec.algo);
}

std::vector<FieldDescription> describe_config(const std::string& algo, const Settings& settings) {
  if (algo == "dqn") return describe(configured<DqnConfig>(algo, settings));
  if (algo == "tc-dqn") return describe(configured<TcDqnConfig>(algo, settings));
  if (algo == "ddpg") return describe(configured<DdpgConfig>(algo, settings));
  if (algo == "tc-ddpg") return describe(configured<TcDdpgConfig>(algo, settings));
  unknown_algo(algo);
}

}  // namespace tcrl::agents
