// The in-process training loop behind tcrl-train: one environment, one agent, no network.
#pragma once

#include <functional>

#include <nlohmann/json.hpp>

#include "agents/settings.h"
#include "run_options.h"

namespace tcrl::clients {

// Called after each training episode with its JSON line and the current steps/s.
using EpisodeCallback = std::function<void(const nlohmann::json& episode, double steps_per_s)>;

// Trains as options say (finish_run_options() already applied), then runs
// options.eval_episodes greedy episodes on fresh seeded starts. Returns the summary
// object. Throws agents::ConfigError on bad settings.
nlohmann::json train(const RunOptions& options, const agents::Settings& settings,
                     const EpisodeCallback& on_episode);

}  // namespace tcrl::clients
