// Named bundles of run settings. "tcrl" is tcrl's own defaults; "paper" is the paper's
// cart-pole setup as its reference code has it (docs/ALGORITHMS.md, "The paper preset"):
// 24-24 nets, a 2 000-transition replay, epsilon multiplied by 0.999 per step down to 0.01,
// a target copy at every episode end, a time-limit end treated as terminal, -100 when the
// pole falls early, and the stop rule as the paper writes it (a last-10 mean of 490 or
// more). On pendulum the paper states only its exploration noise (Ornstein-Uhlenbeck).
// "building-15min" is the server's preset of that name (agents/session_presets.h): on the
// cooling plant it replaces the physical ranges tcrl's own preset declares, so the plant's
// raw signals reach the session as a new user's would. In tcrl-train it also keeps the
// best policy, validated every 20 training episodes (--keep-best 20; docs/ALGORITHMS.md).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "agents/settings.h"
#include "clients/run_report.h"

namespace tcrl::clients {

struct Preset {
  agents::Settings settings;                // agent settings, beneath a config file and --set
  std::optional<double> early_fall_reward;  // unless --early-fall-reward is given
  std::optional<SolveRule> solve_rule;      // none: the env's usual rule
  int keep_best_every = 0;                  // tcrl-train, unless --keep-best is given; 0: never
  // mpc on a plant whose planner gains from weighing the incumbent's action (the heat pump):
  // --incumbent-candidate, unless --no-incumbent-candidate is given.
  bool incumbent_candidate = false;
};

const std::vector<std::string>& preset_names();

// The preset for an environment and algorithm. Throws std::invalid_argument for an
// unknown name.
Preset preset(const std::string& name, const std::string& env, const std::string& algo);

}  // namespace tcrl::clients
