// The two bounds on the numbers a session learns from. Raw plant signals (watts, pascals)
// may be as large as kMaxRawSignal: a session scales them in double precision. What reaches
// the float32 learning core, scaled, must be within kMaxCoreSignal (proto's kMaxMagnitude,
// the wire's bound on unscaled learning signals, is the same number).
#pragma once

namespace tcrl::agents {

constexpr double kMaxRawSignal = 1e30;
constexpr double kMaxCoreSignal = 1e6;

}  // namespace tcrl::agents
