// Builds an agent from an algorithm name, spaces, settings and a seed.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/config_fields.h"
#include "agents/settings.h"

namespace tcrl::agents {

// The algorithm names tcrl accepts, as they appear on flags and on the wire.
const std::vector<std::string>& algorithm_names();

struct AgentSpec {
  std::string algo;    // one of algorithm_names()
  int obs_dim = 0;
  ActionSpace action;
  Settings settings;   // config overrides, validated against the algorithm's config
  std::uint64_t seed = 0;
};

// Throws ConfigError naming the field (algo, obs_dim, action or a config field).
std::unique_ptr<Agent> make_agent(const AgentSpec& spec);

// About how many bytes the agent make_agent(spec) builds will allocate (its nets with their
// Adam moments and batch buffers, two policy copies, the full replay buffer), so a server can
// refuse a session before building it. Throws ConfigError like make_agent.
std::size_t estimated_memory_bytes(const AgentSpec& spec);

// The algorithm's effective config (defaults plus settings), field by field.
// Throws ConfigError like make_agent.
std::vector<FieldDescription> describe_config(const std::string& algo, const Settings& settings);

}  // namespace tcrl::agents
