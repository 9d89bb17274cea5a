// The one random generator type of the learning core: seeded, reproducible.
#pragma once

#include <cstdint>
#include <random>

namespace tcrl::nn {

using Rng = std::mt19937_64;

}  // namespace tcrl::nn
