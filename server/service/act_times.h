// How long a session's acts take (a planning session's decisions above all): the last
// kWindow of them, with their median and 99th percentile for stats and the metrics.
// Not thread-safe: its owner guards it.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tcrl::service {

class ActTimes {
 public:
  static constexpr std::size_t kWindow = 1024;

  void add(std::chrono::steady_clock::duration took) {
    window_[next_] = std::chrono::duration<double, std::milli>(took).count();
    next_ = (next_ + 1) % kWindow;
    ++count_;
  }
  struct Summary {
    std::int64_t acts = 0;  // all acts timed, the window's and before
    double median_ms = 0.0, p99_ms = 0.0;
  };
  Summary summary() const {
    const std::size_t n = static_cast<std::size_t>(std::min<std::int64_t>(count_, kWindow));
    if (n == 0) return {};
    std::vector<double> sorted(window_.begin(), window_.begin() + static_cast<std::ptrdiff_t>(n));
    std::sort(sorted.begin(), sorted.end());
    return {count_, sorted[n / 2], sorted[std::min(n - 1, n * 99 / 100)]};
  }

 private:
  std::array<double, kWindow> window_{};
  std::size_t next_ = 0;
  std::int64_t count_ = 0;
};

}  // namespace tcrl::service
