// Which call into an FMU's code runs now, and since when: FmuInstance marks each call with a
// WatchedCall, and tcrl-fmu's watchdog (fmu_process_guard.h) ends a call that hangs. One
// call at a time (the FMU runs on one thread); reading it is safe from any thread.
#pragma once

#include <chrono>
#include <optional>

namespace tcrl::fmu {

class WatchedCall {
 public:
  // name: the FMI function, a string literal.
  explicit WatchedCall(const char* name);
  ~WatchedCall();
  WatchedCall(const WatchedCall&) = delete;
  WatchedCall& operator=(const WatchedCall&) = delete;

 private:
  const char* outer_;  // the call this one runs inside, if any
};

struct RunningCall {
  const char* name;
  std::chrono::steady_clock::duration running_for;
};
// The call running now, if one is.
std::optional<RunningCall> running_call();

}  // namespace tcrl::fmu
