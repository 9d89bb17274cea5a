#include "clients/fmu/fmu_process_guard.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "clients/fmu/fmu_call_watch.h"

namespace tcrl::fmu {
namespace {

// Everything the handlers need, made before the FMU's code runs and never freed.
char fmu_name[512] = "the FMU";
char aftermath[1024] = " The server and its sessions are unaffected.\n";  // what the user can do next
std::vector<const char*>* unpacked_paths = nullptr;  // files first, then directories, deepest first
std::atomic<bool> guarded{false};
std::atomic<bool> finished{false};
constexpr std::size_t kSignalStackBytes = 1 << 16;
alignas(16) char signal_stack[kSignalStackBytes];

void say(const char* text) {
  const ssize_t ignored = ::write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

void remove_unpacked() {
  if (unpacked_paths == nullptr) return;
  for (const char* path : *unpacked_paths) {
    if (::unlink(path) != 0) ::rmdir(path);
  }
}

[[noreturn]] void end(const char* what, int status) {
  say("\ntcrl-fmu: ");
  say(fmu_name);
  say(what);
  say(aftermath);
  remove_unpacked();
  ::_exit(status);
}

extern "C" void on_fatal_signal(int) { end(" crashed this process (a fatal signal inside its code); exit status 3.", kExitFmuCrashed); }

extern "C" void on_stop_signal(int signal) {
  say(signal == SIGINT ? "\ntcrl-fmu: interrupted (SIGINT)" : "\ntcrl-fmu: stopped (SIGTERM)");
  say("; the unpacked FMU is removed.\n");
  remove_unpacked();
  ::signal(signal, SIG_DFL);  // ends as the signal says, for the shell
  ::raise(signal);
}

extern "C" void on_unexpected_exit() {
  if (finished.load()) return;
  end(" ended the process itself (it called exit()) before the run was over; exit status 3.", kExitFmuCrashed);
}

void list_unpacked(const std::filesystem::path& dir) {
  auto* paths = new std::vector<const char*>();  // lives to the end of the process, as the handlers may need it
  std::vector<std::string> files, dirs;
  std::error_code error;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, error); !error && it != std::filesystem::recursive_directory_iterator();
       it.increment(error)) {
    (it->is_directory() ? dirs : files).push_back(it->path().string());
  }
  std::sort(dirs.begin(), dirs.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  dirs.push_back(dir.string());
  for (const auto* group : {&files, &dirs}) {
    for (const std::string& path : *group) paths->push_back(strdup(path.c_str()));
  }
  unpacked_paths = paths;
}

void catch_signals() {
  stack_t stack{};
  stack.ss_sp = signal_stack;
  stack.ss_size = kSignalStackBytes;
  ::sigaltstack(&stack, nullptr);  // a stack overflow leaves no room on the thread's own stack
  struct sigaction fatal {};
  fatal.sa_handler = &on_fatal_signal;
  fatal.sa_flags = SA_ONSTACK;
  sigemptyset(&fatal.sa_mask);
  for (int signal : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::sigaction(signal, &fatal, nullptr);
  struct sigaction stop {};
  stop.sa_handler = &on_stop_signal;
  sigemptyset(&stop.sa_mask);
  for (int signal : {SIGINT, SIGTERM}) ::sigaction(signal, &stop, nullptr);
  std::atexit(&on_unexpected_exit);
}

}  // namespace

// Ends the process when one FMU call runs longer than the timeout. Its message is written
// with write() from buffers made here: the hung call may hold a lock malloc needs.
struct ProcessGuard::Watchdog {
  explicit Watchdog(double timeout_seconds)
      : timeout(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(timeout_seconds))),
        thread([this, timeout_seconds] { run(timeout_seconds); }) {}
  ~Watchdog() {
    {
      std::lock_guard lock(mutex);
      stop = true;
    }
    wake.notify_one();
    thread.join();
  }
  void run(double timeout_seconds) {
    char message[256];
    std::unique_lock lock(mutex);
    while (!wake.wait_for(lock, std::chrono::milliseconds(100), [this] { return stop; })) {
      const auto call = running_call();
      if (!call || call->running_for < timeout) continue;
      std::snprintf(message, sizeof message, "'s %s has run for more than %.0f s (--step-timeout): it hangs; exit status 4.",
                    call->name, timeout_seconds);
      end(message, kExitFmuHung);
    }
  }
  const std::chrono::steady_clock::duration timeout;
  std::mutex mutex;
  std::condition_variable wake;
  bool stop = false;
  std::thread thread;
};

ProcessGuard::ProcessGuard(const std::filesystem::path& unpacked_dir, const std::string& fmu, double step_timeout_seconds) {
  if (guarded.exchange(true)) throw std::logic_error("a process has one ProcessGuard");
  std::snprintf(fmu_name, sizeof fmu_name, "the FMU %s", fmu.c_str());
  list_unpacked(unpacked_dir);
  catch_signals();
  if (step_timeout_seconds > 0) watchdog_ = std::make_unique<Watchdog>(step_timeout_seconds);
}

ProcessGuard::~ProcessGuard() = default;

void ProcessGuard::set_session(const std::string& session) {
  std::snprintf(aftermath, sizeof aftermath,
                " The server and session %s are unaffected: run tcrl-fmu again with --session %s to go on learning in "
                "it.\n",
                session.c_str(), session.c_str());
}

void ProcessGuard::done() {
  finished = true;
  watchdog_.reset();
}

}  // namespace tcrl::fmu
