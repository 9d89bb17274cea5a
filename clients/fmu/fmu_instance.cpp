#include "clients/fmu/fmu_instance.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>

#include "clients/fmu/fmu_call_watch.h"

namespace tcrl::fmu {
namespace {

constexpr std::size_t kRecentMessages = 8;

extern "C" void log_message(fmi2ComponentEnvironment environment, fmi2String, fmi2Status status, fmi2String category,
                            fmi2String message, ...) {
  if (environment == nullptr) return;
  char text[2048];
  va_list args;
  va_start(args, message);
  std::vsnprintf(text, sizeof text, message ? message : "", args);
  va_end(args);
  static_cast<FmuInstance*>(environment)->log(status, category ? category : "", text);
}

extern "C" void* allocate_memory(std::size_t count, std::size_t size) { return std::calloc(count, size); }
extern "C" void free_memory(void* memory) { std::free(memory); }

}  // namespace

const char* status_name(fmi2Status status) {
  switch (status) {
    case fmi2OK: return "fmi2OK";
    case fmi2Warning: return "fmi2Warning";
    case fmi2Discard: return "fmi2Discard";
    case fmi2Error: return "fmi2Error";
    case fmi2Fatal: return "fmi2Fatal";
    case fmi2Pending: return "fmi2Pending";
  }
  return "an unknown status";
}

FmuInstance::FmuInstance(const FmuLibrary& library, const ModelDescription& description, const std::string& resources,
                         const std::string& where, FmuLogSink sink)
    : f_(library.functions()), where_(where), sink_(std::move(sink)) {
  callbacks_ = {&log_message, &allocate_memory, &free_memory, nullptr, this};
  const std::string resource_uri = "file://" + resources;
  const WatchedCall watched("fmi2Instantiate");
  component_ = f_.instantiate(description.model_identifier.c_str(), fmi2CoSimulation, description.guid.c_str(),
                              resource_uri.c_str(), &callbacks_, fmi2False, fmi2False);
  if (component_ == nullptr) {
    throw FmuCallError(where_ + ": fmi2Instantiate returned null (the FMU refused to make an instance)" +
                       recent_messages());
  }
}

FmuInstance::~FmuInstance() {
  if (component_ == nullptr || fatal_) return;
  if (kept_state_ != nullptr) f_.free_fmu_state(component_, &kept_state_);
  f_.free_instance(component_);
}

bool FmuInstance::keep_state() {
  if (f_.get_fmu_state == nullptr || f_.set_fmu_state == nullptr || f_.free_fmu_state == nullptr) return false;
  fmi2FMUstate state = nullptr;
  const WatchedCall watched("fmi2GetFMUstate");
  if (f_.get_fmu_state(component_, &state) != fmi2OK || state == nullptr) return false;
  if (kept_state_ != nullptr) f_.free_fmu_state(component_, &kept_state_);
  kept_state_ = state;
  return true;
}

void FmuInstance::restore_kept_state() {
  const WatchedCall watched("fmi2SetFMUstate");
  check(f_.set_fmu_state(component_, kept_state_), "fmi2SetFMUstate");
}

void FmuInstance::log(fmi2Status status, const std::string& category, const std::string& message) {
  std::string line = "[";  // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a + chain here
  line += status_name(status);
  if (!category.empty()) line += " " + category;
  line += "] ";
  line += message;
  recent_.push_back(std::move(line));
  if (recent_.size() > kRecentMessages) recent_.pop_front();
  if (sink_) sink_(status, category, message);
}

std::string FmuInstance::recent_messages() const {
  if (recent_.empty()) return "";
  std::string text = "; the FMU logged:";
  for (const auto& line : recent_) text += "\n  " + line;
  return text;
}

void FmuInstance::check(fmi2Status status, const char* call) {
  if (status == fmi2Fatal) fatal_ = true;
  if (status >= fmi2Error) {
    throw FmuCallError(where_ + ": " + call + " returned " + status_name(status) + recent_messages());
  }
}

void FmuInstance::setup_experiment(double start_time, std::optional<double> stop_time) {
  const WatchedCall watched("fmi2SetupExperiment");
  check(f_.setup_experiment(component_, fmi2False, 0.0, start_time, stop_time ? fmi2True : fmi2False,
                            stop_time.value_or(0.0)),
        "fmi2SetupExperiment");
}
void FmuInstance::enter_initialization_mode() {
  const WatchedCall watched("fmi2EnterInitializationMode");
  check(f_.enter_initialization_mode(component_), "fmi2EnterInitializationMode");
}
void FmuInstance::exit_initialization_mode() {
  const WatchedCall watched("fmi2ExitInitializationMode");
  check(f_.exit_initialization_mode(component_), "fmi2ExitInitializationMode");
}
void FmuInstance::reset() {
  const WatchedCall watched("fmi2Reset");
  check(f_.reset(component_), "fmi2Reset");
}
void FmuInstance::terminate() {
  const WatchedCall watched("fmi2Terminate");
  check(f_.terminate(component_), "fmi2Terminate");
}

double FmuInstance::get(const ScalarVariable& v) {
  const WatchedCall watched("fmi2Get*");
  const fmi2ValueReference vr = v.value_reference;
  switch (v.type) {
    case VariableType::real: {
      fmi2Real value = 0;
      check(f_.get_real(component_, &vr, 1, &value), "fmi2GetReal");
      return value;
    }
    case VariableType::integer:
    case VariableType::enumeration: {
      fmi2Integer value = 0;
      check(f_.get_integer(component_, &vr, 1, &value), "fmi2GetInteger");
      return value;
    }
    case VariableType::boolean: {
      fmi2Boolean value = 0;
      check(f_.get_boolean(component_, &vr, 1, &value), "fmi2GetBoolean");
      return value ? 1.0 : 0.0;
    }
    case VariableType::string: break;
  }
  throw std::invalid_argument(where_ + ": " + v.name + " is a String; tcrl-fmu reads numbers only");
}

void FmuInstance::get(const std::vector<const ScalarVariable*>& variables, std::vector<double>& values) {
  values.resize(variables.size());
  refs_.clear();
  real_at_.clear();
  for (std::size_t i = 0; i < variables.size(); ++i) {
    if (variables[i]->type != VariableType::real) {
      values[i] = get(*variables[i]);
      continue;
    }
    refs_.push_back(variables[i]->value_reference);
    real_at_.push_back(i);
  }
  if (refs_.empty()) return;
  reals_.resize(refs_.size());
  const WatchedCall watched("fmi2GetReal");
  check(f_.get_real(component_, refs_.data(), refs_.size(), reals_.data()), "fmi2GetReal");
  for (std::size_t k = 0; k < refs_.size(); ++k) values[real_at_[k]] = reals_[k];
}

void FmuInstance::set(const ScalarVariable& v, double value) {
  const WatchedCall watched("fmi2Set*");
  const fmi2ValueReference vr = v.value_reference;
  switch (v.type) {
    case VariableType::real:
      check(f_.set_real(component_, &vr, 1, &value), "fmi2SetReal");
      return;
    case VariableType::integer:
    case VariableType::enumeration: {
      const fmi2Integer integer = static_cast<fmi2Integer>(std::lround(value));
      check(f_.set_integer(component_, &vr, 1, &integer), "fmi2SetInteger");
      return;
    }
    case VariableType::boolean: {
      const fmi2Boolean boolean = value != 0.0 ? fmi2True : fmi2False;
      check(f_.set_boolean(component_, &vr, 1, &boolean), "fmi2SetBoolean");
      return;
    }
    case VariableType::string: break;
  }
  throw std::invalid_argument(where_ + ": " + v.name + " is a String; tcrl-fmu sets numbers only");
}

fmi2Status FmuInstance::do_step(double time, double step) {
  const WatchedCall watched("fmi2DoStep");
  const fmi2Status status = f_.do_step(component_, time, step, fmi2True);
  if (status == fmi2Fatal) fatal_ = true;
  return status;
}

bool FmuInstance::model_terminated() {
  if (f_.get_boolean_status == nullptr || fatal_) return false;
  fmi2Boolean terminated = fmi2False;
  return f_.get_boolean_status(component_, fmi2Terminated, &terminated) == fmi2OK && terminated == fmi2True;
}

}  // namespace tcrl::fmu
