#include "clients/fmu/fmu_call_watch.h"

#include <atomic>

namespace tcrl::fmu {
namespace {

using Clock = std::chrono::steady_clock;

std::atomic<const char*> call_name{nullptr};
std::atomic<Clock::rep> call_started{0};

}  // namespace

WatchedCall::WatchedCall(const char* name) : outer_(call_name.load()) {
  if (outer_ != nullptr) return;  // inside another watched call, which goes on being timed
  call_started = Clock::now().time_since_epoch().count();
  call_name = name;
}

WatchedCall::~WatchedCall() {
  if (outer_ == nullptr) call_name = nullptr;
}

std::optional<RunningCall> running_call() {
  const char* name = call_name.load();
  if (name == nullptr) return std::nullopt;
  const Clock::time_point started{Clock::duration(call_started.load())};
  return RunningCall{name, Clock::now() - started};
}

}  // namespace tcrl::fmu
