#include "agents/session_presets.h"

#include "agents/agent_factory.h"

namespace tcrl::agents {

const std::vector<std::string>& session_preset_names() {
  static const std::vector<std::string> names = {"tcrl", "paper", "building-15min"};
  return names;
}

Settings session_preset(const std::string& name, const std::string& algo) {
  const Algorithm& algorithm = find_algorithm(algo);
  if (name == "tcrl") return {};
  if (algorithm.name == "mpc") {
    // A planner's settings are the horizon and its search, not a learning rule's: a preset
    // for 15-minute building steps plans a day ahead in hour-long blocks.
    if (name == "building-15min") return {{"horizon", 96.0}, {"block", 4.0}, {"samples", 256.0}, {"elites", 24.0}, {"iterations", 4.0}, {"refine_sweeps", 6.0}};
    if (name == "paper") throw ConfigError("preset", "preset paper has no settings for mpc (the paper has no planner): use tcrl or building-15min");
  }
  const ActionKind kind = algorithm.first_kind();
  if (name == "paper") {
    if (kind == ActionKind::box) return {{"noise", std::string("ou")}};
    if (kind == ActionKind::hybrid) {
      throw ConfigError("preset", "preset paper has no settings for " + algo +
                                      " (the paper gives its hybrid no settings of its own): use tcrl or building-15min");
    }
    return {{"hidden", std::string("24,24")},
            {"lr", 1e-3},
            {"batch", 64.0},
            {"gamma", 0.99},
            {"replay_capacity", 2000.0},
            {"learning_starts", 1000.0},
            {"updates_per_step", 1.0},
            {"eps_start", 1.0},
            {"eps_end", 0.01},
            {"eps_schedule", std::string("exponential")},
            {"eps_decay", 0.999},
            {"loss", std::string("mse")},
            {"target_update", std::string("episode")},
            {"double_dqn", false},
            {"grad_clip", 0.0},
            {"bootstrap_truncated", false}};
  }
  if (name == "building-15min") {
    // A set-point or stage is valued over about 20 steps (5 hours) and learned at twice the
    // default rate, valves over about 100 (a day); continuous settings learn from two
    // critics (clipped double-Q): docs/ALGORITHMS.md, "Tuning for a plant", has the
    // measurements.
    constexpr double discrete_gamma = 0.95, continuous_gamma = 0.99, discrete_lr = 3e-3;
    Settings s = {{"obs_scaling", std::string("running")}};
    if (kind == ActionKind::hybrid) {
      s["dqn_gamma"] = discrete_gamma;
      s["dqn_lr"] = discrete_lr;
      s["ddpg_gamma"] = continuous_gamma;
      s["ddpg_twin_critic"] = true;
    } else if (kind == ActionKind::discrete) {
      s["gamma"] = discrete_gamma;
      s["lr"] = discrete_lr;
    } else {
      s["gamma"] = continuous_gamma;
      s["twin_critic"] = true;
    }
    return s;
  }
  throw ConfigError("preset", "preset \"" + name + "\" is unknown: expected " + join(session_preset_names(), ", "));
}

}  // namespace tcrl::agents
