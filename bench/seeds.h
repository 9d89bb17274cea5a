// A benchmark's --seeds list: seeds and ranges such as 101-110 or 1,2,5.
#pragma once

#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace tcrl::bench {

// A seed of a --seeds list: digits only.
inline std::uint64_t seed_of(const std::string& text, const std::string& whole) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
    throw std::invalid_argument("--seeds " + whole + ": expected seeds and ranges such as 101-110 or 1,2,5");
  }
  return std::stoull(text);
}

// Throws std::invalid_argument, naming the list, on anything else, a range that runs
// backwards, or no seed at all.
inline std::vector<std::uint64_t> seeds_of(const std::string& text) {
  std::vector<std::uint64_t> out;
  std::stringstream parts(text);
  for (std::string part; std::getline(parts, part, ',');) {
    const auto dash = part.find('-');
    const std::uint64_t lo = seed_of(part.substr(0, dash), text);
    const std::uint64_t hi = dash == std::string::npos ? lo : seed_of(part.substr(dash + 1), text);
    if (hi < lo) throw std::invalid_argument("seed range " + part + " runs backwards");
    for (std::uint64_t s = lo; s <= hi; ++s) out.push_back(s);
  }
  if (out.empty()) throw std::invalid_argument("no seeds given");
  return out;
}

}  // namespace tcrl::bench
