// The Q / critic target update shared by every agent: a hard copy every `every` gradient
// steps or at every episode end, or a Polyak step after each gradient step; refused when
// TC's gate says L_TC > eta.
#pragma once

#include <cstdint>
#include <optional>

#include "agents/agent.h"
#include "agents/config.h"
#include "nn/mlp.h"
#include "nn/state_io.h"

namespace tcrl::agents {

struct TargetSchedule {
  TargetUpdate rule = TargetUpdate::hard;
  int every = 100;               // gradient steps between hard copies (rule hard)
  float tau = 0.005f;            // Polyak rate (rule polyak)
  std::optional<float> tc_eta;   // gate; none = always update
};

class TargetUpdater {
 public:
  explicit TargetUpdater(const TargetSchedule& schedule) : schedule_(schedule) {}

  // Rule episode: an observed transition ended an episode, so a copy is owed.
  void episode_ended() {
    if (schedule_.rule == TargetUpdate::episode) copy_owed_ = true;
  }

  // After gradient step number stats.gradient_steps. applied is false when the step was
  // dropped (non-finite loss): a hard copy that falls due then is owed and taken after the
  // next applied step, so none is lost. A copy or Polyak step is counted in
  // stats.target_updates, or in stats.skipped_target_updates when the gate refuses it.
  // Returns whether the target was updated.
  bool after_step(bool applied, float tc_loss, const nn::Mlp& online, nn::Mlp& target, AgentStats& stats) {
    const bool polyak = schedule_.rule == TargetUpdate::polyak;
    if (schedule_.rule == TargetUpdate::hard && stats.gradient_steps % schedule_.every == 0) copy_owed_ = true;
    if (!applied || (!polyak && !copy_owed_)) return false;
    copy_owed_ = false;
    if (schedule_.tc_eta && tc_loss > *schedule_.tc_eta) {
      ++stats.skipped_target_updates;
      return false;
    }
    update(online, target);
    ++stats.target_updates;
    return true;
  }

  // The rule's update of one target from its online net, ungated and uncounted: for a
  // second net that follows the decisions after_step made for the first.
  void update(const nn::Mlp& online, nn::Mlp& target) const {
    if (schedule_.rule == TargetUpdate::polyak) {
      target.polyak_from(online, schedule_.tau);
    } else {
      target.copy_weights_from(online);
    }
  }

  bool copy_owed() const { return copy_owed_; }
  void save(nn::StateWriter& out) const { out.u64(copy_owed_ ? 1 : 0); }
  void load(nn::StateReader& in) { copy_owed_ = in.u64() != 0; }

 private:
  TargetSchedule schedule_;
  bool copy_owed_ = false;
};

}  // namespace tcrl::agents
