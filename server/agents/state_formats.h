// The checkpoint formats, one number for a session's whole checkpoint (the service's
// metadata, service/session_record.h, and the agents' learning state), named by what each
// one added. A reader of an older format fills in what it lacked as the comment says.
#pragma once

#include <cstdint>

namespace tcrl::agents {

// Written by tcrl 0.2; format 1 (tcrl 0.1) had other defaults and generators.
constexpr std::uint64_t kFormatOldestRead = 2;
// The session's input scaling state. Before: no scaling.
constexpr std::uint64_t kFormatInputScaling = 3;
// Replay buffers hold only their filled rows (before: every row), and agents no longer keep
// the generator of a policy copy of their own (before: a reader skips it).
constexpr std::uint64_t kFormatFilledReplay = 4;
constexpr std::uint64_t kFormatWithoutAgentPolicy = 4;
// Metadata: the owner (the CURVE key that created the session), the episode history and
// the session's times. Before: no owner, returns only, times unknown.
constexpr std::uint64_t kFormatOwner = 5;
// Each agent (each hybrid head) keeps what a live session's configure changes: the learning
// switch, the gradient-step schedule's origin, the env step its exploration schedule
// started at; the metadata keeps the configure records. Before: on, 0, 0, never configured.
constexpr std::uint64_t kFormatWithLiveSettings = 6;
// The input warm-up: what auto scaling decided, the reward factor, the transitions held
// until the statistics hold. Before: the warm-up is over.
constexpr std::uint64_t kFormatScalingWarmup = 7;
// The kept best policy (its nets and input scaling, after the input state; empty when none)
// and, in the metadata, the evaluation rounds. Before: none kept.
constexpr std::uint64_t kFormatKeptPolicy = 8;
// An mpc plant model's feature normalisation and the transitions it holds until it is
// decided. Before: none (the identity), nothing held.
constexpr std::uint64_t kFormatModelNormalization = 9;
// What this build writes.
constexpr std::uint64_t kFormatNewest = kFormatModelNormalization;

}  // namespace tcrl::agents
