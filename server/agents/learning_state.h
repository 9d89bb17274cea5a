// What every agent checkpoints beside its nets, optimisers, training generators and target
// updater: the replay buffer, its own policy's generator and the counters.
#pragma once

#include "agents/agent.h"
#include "agents/policy.h"
#include "agents/replay_buffer.h"
#include "nn/state_io.h"

namespace tcrl::agents {

inline void save_learning_state(nn::StateWriter& out, const ReplayBuffer& replay, const Policy& policy,
                                const AgentStats& s) {
  replay.save(out);
  policy.save_rng(out);
  out.i64(s.env_steps);
  out.i64(s.gradient_steps);
  out.i64(s.target_updates);
  out.i64(s.skipped_target_updates);
  out.i64(s.nonfinite_steps);
  out.f32(s.last_td_loss);
  out.f32(s.last_tc_loss);
}

// Throws std::runtime_error when the stored replay does not fit this one.
inline void load_learning_state(nn::StateReader& in, ReplayBuffer& replay, Policy& policy, AgentStats& s) {
  replay.load(in);
  policy.load_rng(in);
  s.env_steps = in.i64();
  s.gradient_steps = in.i64();
  s.target_updates = in.i64();
  s.skipped_target_updates = in.i64();
  s.nonfinite_steps = in.i64();
  s.last_td_loss = in.f32();
  s.last_tc_loss = in.f32();
}

}  // namespace tcrl::agents
