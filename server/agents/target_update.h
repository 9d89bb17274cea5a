// The Q / critic target update shared by every agent: a hard copy every `every` gradient
// steps or a Polyak step after each one, refused when TC's gate says L_TC > eta.
#pragma once

#include <cstdint>
#include <optional>

#include "agents/agent.h"
#include "agents/config.h"
#include "nn/mlp.h"

namespace tcrl::agents {

struct TargetSchedule {
  TargetUpdate rule = TargetUpdate::hard;
  int every = 100;               // gradient steps between hard copies
  float tau = 0.005f;            // Polyak rate
  std::optional<float> tc_eta;   // gate; none = always update
};

// Runs the update due after stats.gradient_steps steps; counts it in stats.target_updates,
// or in stats.skipped_target_updates when the gate refuses it.
inline void update_target(const TargetSchedule& schedule, float tc_loss, const nn::Mlp& online,
                          nn::Mlp& target, AgentStats& stats) {
  const bool polyak = schedule.rule == TargetUpdate::polyak;
  if (!polyak && stats.gradient_steps % schedule.every != 0) return;
  if (schedule.tc_eta && tc_loss > *schedule.tc_eta) {
    ++stats.skipped_target_updates;
    return;
  }
  if (polyak) {
    target.polyak_from(online, schedule.tau);
  } else {
    target.copy_weights_from(online);
  }
  ++stats.target_updates;
}

}  // namespace tcrl::agents
