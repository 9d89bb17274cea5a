// What every agent checkpoints beside its nets, optimisers, training generators and target
// updater: the replay buffer and the counters.
#pragma once

#include "agents/agent.h"
#include "agents/replay_buffer.h"
#include "agents/state_formats.h"
#include "agents/update_schedule.h"
#include "nn/rng.h"
#include "nn/state_io.h"

namespace tcrl::agents {


inline void save_live_state(nn::StateWriter& out, const UpdateSchedule& schedule, std::int64_t exploration_from) {
  schedule.save(out);
  out.i64(exploration_from);
}

// Returns the env step the exploration schedule started at.
inline std::int64_t load_live_state(nn::StateReader& in, UpdateSchedule& schedule) {
  if (in.format() < kFormatWithLiveSettings) {
    schedule = UpdateSchedule{};
    return 0;
  }
  schedule.load(in);
  const std::int64_t exploration_from = in.i64();
  if (exploration_from < 0) throw std::runtime_error("checkpoint's exploration schedule starts before step 0");
  return exploration_from;
}

inline void save_learning_state(nn::StateWriter& out, const ReplayBuffer& replay, const AgentStats& s) {
  replay.save(out);
  out.i64(s.env_steps);
  out.i64(s.gradient_steps);
  out.i64(s.target_updates);
  out.i64(s.skipped_target_updates);
  out.i64(s.nonfinite_steps);
  out.f32(s.last_td_loss);
  out.f32(s.last_tc_loss);
}

// n_actions: the discrete actions the replay's transitions may hold (0 without).
inline void load_learning_state(nn::StateReader& in, ReplayBuffer& replay, int n_actions, AgentStats& s) {
  replay.load(in, n_actions);
  if (in.format() < kFormatWithoutAgentPolicy) {
    nn::Rng unused;
    in.rng(unused);
  }
  s.env_steps = in.i64();
  s.gradient_steps = in.i64();
  s.target_updates = in.i64();
  s.skipped_target_updates = in.i64();
  s.nonfinite_steps = in.i64();
  s.last_td_loss = in.f32();
  s.last_tc_loss = in.f32();
  if (s.env_steps < 0 || s.gradient_steps < 0 || s.target_updates < 0 || s.skipped_target_updates < 0 ||
      s.nonfinite_steps < 0) {
    throw std::runtime_error("checkpoint's learning counters are negative");
  }
}

}  // namespace tcrl::agents
