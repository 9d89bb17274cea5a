// Named bundles of agent settings a session can start from (create's "preset"; the
// session's own config goes on top):
//   tcrl            tcrl's defaults (docs/ALGORITHMS.md, "Defaults, and why")
//   paper           the paper's settings: for DQN and TC-DQN its cart-pole reference code's
//                   (24-24 nets, a 2 000-transition replay, epsilon x0.999 per step down to
//                   0.01, a target copy at every episode end, a time-limit end as terminal);
//                   for DDPG and TC-DDPG the exploration noise it states (Ornstein-Uhlenbeck)
//   building-15min  building control at 15-minute steps: gamma 0.95 and lr 3e-3 for a
//                   discrete choice (a horizon of about 20 steps, 5 hours), 0.99 and twin
//                   critics for continuous settings (about 100 steps, a day), and running
//                   input scaling for raw plant signals
#pragma once

#include <string>
#include <vector>

#include "agents/settings.h"

namespace tcrl::agents {

const std::vector<std::string>& session_preset_names();

// The preset's settings for algo. Throws ConfigError (field "preset") for an unknown name
// or a preset that has nothing for algo's kind.
Settings session_preset(const std::string& name, const std::string& algo);

}  // namespace tcrl::agents
