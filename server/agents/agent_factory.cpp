#include "agents/agent_factory.h"

#include "agents/config_fields.h"
#include "agents/ddpg_agent.h"
#include "agents/dqn_agent.h"
#include "agents/policy.h"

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

// A net's weights, gradients and Adam moments, and its per-row forward/backward buffers.
double mlp_bytes(int n_in, const std::vector<int>& hidden, int n_out, int max_batch) {
  double bytes = 0;
  int in = n_in;
  std::vector<int> widths = hidden;
  widths.push_back(n_out);
  for (int out : widths) {
    bytes += 4.0 * 4 * (double(in) * out + out) + 4.0 * max_batch * (2.0 * in + 2.0 * out);
    in = out;
  }
  return bytes;
}

double replay_bytes(int capacity, int obs_dim, int continuous_dim) {
  return double(capacity) * (4.0 * (2.0 * obs_dim + continuous_dim) + 4 + 4 + 2);
}

}  // namespace

std::size_t estimated_memory_bytes(const AgentSpec& spec) {
  const int policy_rows = Policy::kMaxBatch;
  double bytes = 0;
  if (spec.algo == "dqn" || spec.algo == "tc-dqn") {
    const DqnConfig c = spec.algo == "dqn" ? configured<DqnConfig>(spec.algo, spec.settings)
                                           : static_cast<DqnConfig>(configured<TcDqnConfig>(spec.algo, spec.settings));
    const int n = spec.action.n;
    bytes = mlp_bytes(spec.obs_dim, c.hidden, n, 2 * c.batch) + mlp_bytes(spec.obs_dim, c.hidden, n, c.batch) +
            2 * mlp_bytes(spec.obs_dim, c.hidden, n, policy_rows) + replay_bytes(c.replay_capacity, spec.obs_dim, 0) +
            4.0 * 2 * c.batch * (spec.obs_dim + n);
  } else if (spec.algo == "ddpg" || spec.algo == "tc-ddpg") {
    const DdpgConfig c = spec.algo == "ddpg" ? configured<DdpgConfig>(spec.algo, spec.settings)
                                             : static_cast<DdpgConfig>(configured<TcDdpgConfig>(spec.algo, spec.settings));
    const int a = spec.action.continuous_dim();
    const int critic_in = spec.obs_dim + a;
    bytes = 2 * mlp_bytes(spec.obs_dim, c.actor_hidden, a, c.batch) + mlp_bytes(critic_in, c.critic_hidden, 1, 2 * c.batch) +
            mlp_bytes(critic_in, c.critic_hidden, 1, c.batch) + 2 * mlp_bytes(spec.obs_dim, c.actor_hidden, a, policy_rows) +
            replay_bytes(c.replay_capacity, spec.obs_dim, a) + 4.0 * 2 * c.batch * (critic_in + spec.obs_dim + 2);
  } else {
    unknown_algo(spec.algo);
  }
  return static_cast<std::size_t>(bytes);
}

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
