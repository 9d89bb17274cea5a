#include "clients/presets.h"

#include <stdexcept>

namespace tcrl::clients {

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"tcrl", "paper"};
  return names;
}

Preset preset(const std::string& name, const std::string& env) {
  if (env.rfind("cooling", 0) == 0) {
    if (name == "paper") throw std::invalid_argument("preset paper has no settings for " + env + ": use tcrl");
    // The plant's signals in their units, scaled by their physical ranges (envs/COOLING.md):
    // zone temperatures °C, loads kW, price €/kWh, then the hour as sin and cos.
    return {{{"obs_scaling", std::string("range")},
             {"obs_low", std::vector<double>{18.0, 18.0, 0.0, 0.0, 0.0, -1.0, -1.0}},
             {"obs_high", std::vector<double>{27.0, 27.0, 60.0, 45.0, 0.5, 1.0, 1.0}}},
            std::nullopt,
            std::nullopt};
  }
  if (name == "tcrl") return {};
  if (name != "paper") {
    throw std::invalid_argument("preset \"" + name + "\" is unknown: expected tcrl or paper");
  }
  if (env == "pendulum") return {{{"noise", std::string("ou")}}, std::nullopt, std::nullopt};
  return {{{"hidden", std::string("24,24")},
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
           {"bootstrap_truncated", false}},
          -100.0,
          SolveRule{10, 490.0, false}};
}

}  // namespace tcrl::clients
