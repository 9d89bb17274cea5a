// What every agent checkpoints beside its nets, optimisers, training generators and target
// updater: the replay buffer and the counters.
#pragma once

#include "agents/agent.h"
#include "agents/replay_buffer.h"
#include "nn/rng.h"
#include "nn/state_io.h"

namespace tcrl::agents {

// Checkpoints before this format also held, after the replay buffer, the generator of a
// policy copy agents kept for themselves; a reader skips it.
constexpr std::uint64_t kFormatWithoutAgentPolicy = 4;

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
