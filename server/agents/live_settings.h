// Which settings a running session may change (the configure op), and why the others are
// fixed for its life. Live: the learning rates, the update-to-data ratio and the
// exploration schedule (epsilon, or the noise scale and its decay), a planning agent's
// search settings that leave its buffers' sizes as they are (iterations, elites, the first
// spread, the comfort margin, the exploration probability), plus `learning` (on or off),
// which is the session's switch rather than a config field. Each field's row says
// which it is (agents/config_fields.h); this reads the rows of an algorithm.
#pragma once

#include <string>
#include <vector>

#include "agents/settings.h"

namespace tcrl::agents {

// The live settings algo's sessions take, as configure names them (a hybrid's with their
// head's prefix), `learning` first.
std::vector<std::string> live_setting_names(const std::string& algo);

// Checks every name in changes before a session changes anything: `learning` must be a
// boolean; any other name must be one of algo's live settings. Throws ConfigError naming
// the setting and saying why it cannot change live (the nets' shapes, the replay buffer,
// the input scaling the stored transitions carry, the learning rule) or, for a name algo
// does not have, which ones it takes. Values are checked by the agent.
void check_live_settings(const std::string& algo, const Settings& changes);

}  // namespace tcrl::agents
