// An FMU's co-simulation binary, binaries/linux64/<modelIdentifier>.so, loaded with
// dlopen, and the FMI 2.0 entry points tcrl-fmu calls. A missing required symbol is named.
#pragma once

#include <filesystem>
#include <string>

#include "clients/fmu/fmi2.h"

namespace tcrl::fmu {

struct Fmi2Functions {
  fmi2GetVersionTYPE get_version = nullptr;
  fmi2InstantiateTYPE instantiate = nullptr;
  fmi2FreeInstanceTYPE free_instance = nullptr;
  fmi2SetupExperimentTYPE setup_experiment = nullptr;
  fmi2ComponentFunctionTYPE enter_initialization_mode = nullptr;
  fmi2ComponentFunctionTYPE exit_initialization_mode = nullptr;
  fmi2ComponentFunctionTYPE terminate = nullptr;
  fmi2ComponentFunctionTYPE reset = nullptr;
  fmi2GetRealTYPE get_real = nullptr;
  fmi2GetIntegerTYPE get_integer = nullptr;
  fmi2GetBooleanTYPE get_boolean = nullptr;
  fmi2SetRealTYPE set_real = nullptr;
  fmi2SetIntegerTYPE set_integer = nullptr;
  fmi2SetBooleanTYPE set_boolean = nullptr;
  fmi2DoStepTYPE do_step = nullptr;
  fmi2GetBooleanStatusTYPE get_boolean_status = nullptr;  // optional: whether the model ended the simulation
  fmi2GetFMUstateTYPE get_fmu_state = nullptr;             // optional, with canGetAndSetFMUstate
  fmi2SetFMUstateTYPE set_fmu_state = nullptr;
  fmi2FreeFMUstateTYPE free_fmu_state = nullptr;
};

class FmuLibrary {
 public:
  // Loads dir/binaries/linux64/<model_identifier>.so; where names the FMU in messages.
  // Throws std::runtime_error: no linux64 binary (the platforms it has are listed), a
  // library dlopen refuses, a missing symbol, an FMU that reports another FMI version.
  FmuLibrary(const std::filesystem::path& dir, const std::string& model_identifier, const std::string& where);
  ~FmuLibrary();
  FmuLibrary(const FmuLibrary&) = delete;
  FmuLibrary& operator=(const FmuLibrary&) = delete;

  const Fmi2Functions& functions() const { return functions_; }

 private:
  void* handle_ = nullptr;
  Fmi2Functions functions_;
};

}  // namespace tcrl::fmu
