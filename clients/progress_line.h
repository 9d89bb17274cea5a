// The progress line run loops print on stderr: episode, return, mean of the last 10,
// env steps and steps/s. On a terminal it rewrites one line; otherwise it prints a line
// at most once a second, so logs stay short.
#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <string>

namespace tcrl::clients {

class ProgressLine {
 public:
  ProgressLine(std::ostream& out, bool enabled);
  // force prints even when the last line is recent (first, solved, last episode).
  void episode(std::int64_t episode, double episode_return, double mean_10, std::int64_t step,
               double steps_per_s, bool force = false);
  // Ends the rewritten terminal line and prints a closing line (always, when enabled).
  void finish(const std::string& closing_line);

 private:
  std::ostream& out_;
  bool enabled_;
  bool terminal_;
  bool open_line_ = false;
  std::chrono::steady_clock::time_point last_print_{};
};

}  // namespace tcrl::clients
