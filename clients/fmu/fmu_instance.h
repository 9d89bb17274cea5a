// One instance of an FMI 2.0 co-simulation FMU: instantiate, set up the experiment,
// initialise, set inputs, step, read outputs, reset, free. The FMU's log messages arrive
// through the standard's logger callback; the instance keeps the latest ones for error
// reports and hands each to a sink (tcrl-fmu prints them on stderr). A call that returns
// fmi2Error or fmi2Fatal throws FmuCallError with the FMU's own messages; do_step returns
// its status instead, so a caller can end an episode on fmi2Discard or fmi2Error.
#pragma once

#include <deque>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "clients/fmu/fmu_library.h"
#include "clients/fmu/model_description.h"

namespace tcrl::fmu {

class FmuCallError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Receives each message the FMU logs: its status, category and text.
using FmuLogSink = std::function<void(fmi2Status, const std::string& category, const std::string& message)>;

const char* status_name(fmi2Status status);

class FmuInstance {
 public:
  // fmi2Instantiate as co-simulation; a null component throws FmuCallError with the
  // FMU's messages. resources is the unpacked resources/ directory.
  FmuInstance(const FmuLibrary& library, const ModelDescription& description, const std::string& resources,
              const std::string& where, FmuLogSink sink);
  ~FmuInstance();
  FmuInstance(const FmuInstance&) = delete;
  FmuInstance& operator=(const FmuInstance&) = delete;

  void setup_experiment(double start_time, std::optional<double> stop_time);
  void enter_initialization_mode();
  void exit_initialization_mode();
  void reset();
  void terminate();

  // A numeric variable's value as a double (Integer, Boolean and Enumeration converted).
  double get(const ScalarVariable& variable);
  // Reads many variables at once, grouped by type (faster than one call each).
  void get(const std::vector<const ScalarVariable*>& variables, std::vector<double>& values);
  // Sets a numeric variable; Integer, Boolean and Enumeration take the value rounded.
  void set(const ScalarVariable& variable, double value);

  fmi2Status do_step(double time, double step);
  // After do_step returned fmi2Discard: whether the model itself ended the simulation
  // (fmi2GetBooleanStatus(fmi2Terminated)), rather than failing the step.
  bool model_terminated();

  // The FMU's state as it is now, kept to start later episodes from (fmi2GetFMUstate),
  // and going back to it (fmi2SetFMUstate). keep_state() is false when the FMU cannot.
  bool keep_state();
  bool has_kept_state() const { return kept_state_ != nullptr; }
  void restore_kept_state();

  // The latest messages the FMU logged, oldest first, each "[status category] text".
  std::string recent_messages() const;

  // For the logger callback.
  void log(fmi2Status status, const std::string& category, const std::string& message);

 private:
  void check(fmi2Status status, const char* call);

  const Fmi2Functions& f_;
  std::string where_;
  FmuLogSink sink_;
  fmi2CallbackFunctions callbacks_{};
  fmi2Component component_ = nullptr;
  bool fatal_ = false;
  fmi2FMUstate kept_state_ = nullptr;
  std::deque<std::string> recent_;
  std::vector<fmi2ValueReference> refs_;  // get()'s batch of Reals, kept to spare allocations
  std::vector<std::size_t> real_at_;
  std::vector<fmi2Real> reals_;
};

}  // namespace tcrl::fmu
