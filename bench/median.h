// The median of benchmark samples (the mean of the middle two for an even count).
#pragma once

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace tcrl::bench {

inline double median(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("median of no samples");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

}  // namespace tcrl::bench
