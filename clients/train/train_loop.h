// The in-process training loop behind tcrl-train: one environment, one agent, no network.
#pragma once

#include <nlohmann/json.hpp>

#include "agents/settings.h"
#include "clients/episode_runner.h"
#include "clients/run_options.h"

namespace tcrl::clients {

// Trains as options say (finish_run_options() already applied), then runs
// options.eval_episodes greedy episodes on fresh seeded starts. Returns the summary
// object. Throws agents::ConfigError on bad settings.
nlohmann::json train(const RunOptions& options, const agents::Settings& settings,
                     const EpisodeCallback& on_episode);

}  // namespace tcrl::clients
