// The seeded random streams of an agent. Each use of randomness draws from a generator of
// its own, derived from the session's seed, so that switching one feature on (target-action
// noise, say) changes no other draw: two agents with one seed start from the same weights
// and sample the same mini-batches whatever else differs between them.
#pragma once

#include <cstdint>

#include "nn/rng.h"

namespace tcrl::agents {

enum class RandomStream : std::uint64_t {
  init = 1,          // initial weights of every net
  replay = 2,        // mini-batch sampling
  exploration = 3,   // epsilon draws, exploration noise, uniform warm-up actions (the policy's)
  target_noise = 4,  // TC-DDPG's target-action noise
  hybrid_box = 5,    // a hybrid agent's DDPG head: its streams derive from this one's seed
};

// The seed of one stream: SplitMix64 of the session seed and the stream's number, so
// streams of one seed and the same stream of neighbouring seeds are unrelated.
constexpr std::uint64_t stream_seed(std::uint64_t seed, RandomStream stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(stream);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

inline nn::Rng stream_rng(std::uint64_t seed, RandomStream stream) {
  return nn::Rng(stream_seed(seed, stream));
}

}  // namespace tcrl::agents
