// What tcrl-fmu does when the FMU's code, which runs in its process, misbehaves, or the
// process is told to stop. Each case says so on stderr, removes the unpacked FMU, and ends
// the process with a status of its own; the server and its sessions are not touched.
//   a fatal signal (SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT), a stack overflow too (the
//     handler runs on a stack of its own)                                       status 3
//   exit() called from inside the FMU                                           status 3
//   one FMU call running longer than the step timeout (fmu_call_watch.h)        status 4
//   SIGINT or SIGTERM                                                           128 + signal
// One guard per process; the handlers use only write(), unlink(), rmdir() and _exit(),
// which are safe in a signal handler.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

namespace tcrl::fmu {

constexpr int kExitFmuCrashed = 3;
constexpr int kExitFmuHung = 4;

class ProcessGuard {
 public:
  // unpacked_dir: removed on every way out; fmu names the FMU in the messages;
  // step_timeout_seconds 0: no watchdog. Throws std::logic_error for a second guard.
  ProcessGuard(const std::filesystem::path& unpacked_dir, const std::string& fmu, double step_timeout_seconds);
  ~ProcessGuard();  // stops the watchdog; the handlers stay, as the process is ending
  ProcessGuard(const ProcessGuard&) = delete;
  ProcessGuard& operator=(const ProcessGuard&) = delete;

  // The session the run learns in, for the messages (how to resume it).
  void set_session(const std::string& session);
  // The run is over: from here on an exit() is tcrl-fmu's own.
  void done();

 private:
  struct Watchdog;
  std::unique_ptr<Watchdog> watchdog_;
};

}  // namespace tcrl::fmu
