#include "clients/progress_line.h"

#include <cstdio>
#include <iomanip>
#include <ostream>
#include <unistd.h>

namespace tcrl::clients {

ProgressLine::ProgressLine(std::ostream& out, bool enabled)
    : out_(out), enabled_(enabled), terminal_(isatty(STDERR_FILENO) != 0) {}

void ProgressLine::episode(std::int64_t episode, double episode_return, double mean_10,
                           std::int64_t step, double steps_per_s, bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const auto interval = terminal_ ? std::chrono::milliseconds(100) : std::chrono::seconds(1);
  if (!force && now - last_print_ < interval) return;
  last_print_ = now;
  out_ << (terminal_ ? "\r" : "") << "episode " << episode << "  return " << std::fixed
       << std::setprecision(1) << episode_return << "  mean10 " << mean_10 << "  step " << step
       << "  steps/s " << std::setprecision(0) << steps_per_s << (terminal_ ? "   " : "\n")
       << std::defaultfloat << std::flush;
  open_line_ = terminal_;
}

void ProgressLine::finish(const std::string& closing_line) {
  if (!enabled_) return;
  if (open_line_) out_ << '\n';
  out_ << closing_line << '\n' << std::flush;
  open_line_ = false;
}

}  // namespace tcrl::clients
