// The FMI 2.0 co-simulation interface as tcrl-fmu calls it: the standard's types, its
// callback record and the function types of the entry points an FMU's shared library
// exports (FMI 2.0.x, sections 2.1.2-2.1.5 and 4.2), written from the standard's text.
// The test FMUs of envs/fmu and tests/fmu implement the same declarations.
#pragma once

#include <cstddef>

extern "C" {

using fmi2Component = void*;
using fmi2ComponentEnvironment = void*;
using fmi2FMUstate = void*;
using fmi2ValueReference = unsigned int;
using fmi2Real = double;
using fmi2Integer = int;
using fmi2Boolean = int;
using fmi2Char = char;
using fmi2String = const fmi2Char*;
using fmi2Byte = char;

constexpr fmi2Boolean fmi2True = 1;
constexpr fmi2Boolean fmi2False = 0;

enum fmi2Status { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending };
enum fmi2Type { fmi2ModelExchange, fmi2CoSimulation };
enum fmi2StatusKind { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated };

using fmi2CallbackLogger = void (*)(fmi2ComponentEnvironment, fmi2String instance_name, fmi2Status,
                                    fmi2String category, fmi2String message, ...);
using fmi2CallbackAllocateMemory = void* (*)(std::size_t count, std::size_t size);
using fmi2CallbackFreeMemory = void (*)(void*);
using fmi2StepFinished = void (*)(fmi2ComponentEnvironment, fmi2Status);

struct fmi2CallbackFunctions {
  fmi2CallbackLogger logger;
  fmi2CallbackAllocateMemory allocateMemory;
  fmi2CallbackFreeMemory freeMemory;
  fmi2StepFinished stepFinished;
  fmi2ComponentEnvironment componentEnvironment;
};

using fmi2GetVersionTYPE = const char* (*)();
using fmi2InstantiateTYPE = fmi2Component (*)(fmi2String instance_name, fmi2Type, fmi2String guid,
                                              fmi2String resource_location, const fmi2CallbackFunctions*,
                                              fmi2Boolean visible, fmi2Boolean logging_on);
using fmi2FreeInstanceTYPE = void (*)(fmi2Component);
using fmi2SetupExperimentTYPE = fmi2Status (*)(fmi2Component, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                                               fmi2Real start_time, fmi2Boolean stop_time_defined,
                                               fmi2Real stop_time);
using fmi2ComponentFunctionTYPE = fmi2Status (*)(fmi2Component);  // Enter/ExitInitializationMode, Terminate, Reset
using fmi2GetRealTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2Real[]);
using fmi2GetIntegerTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2Integer[]);
using fmi2GetBooleanTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, fmi2Boolean[]);
using fmi2SetRealTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t, const fmi2Real[]);
using fmi2SetIntegerTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t,
                                          const fmi2Integer[]);
using fmi2SetBooleanTYPE = fmi2Status (*)(fmi2Component, const fmi2ValueReference[], std::size_t,
                                          const fmi2Boolean[]);
using fmi2DoStepTYPE = fmi2Status (*)(fmi2Component, fmi2Real current_communication_point,
                                      fmi2Real communication_step_size,
                                      fmi2Boolean no_set_fmu_state_prior_to_current_point);
using fmi2GetFMUstateTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate*);
using fmi2SetFMUstateTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate);
using fmi2FreeFMUstateTYPE = fmi2Status (*)(fmi2Component, fmi2FMUstate*);
using fmi2GetBooleanStatusTYPE = fmi2Status (*)(fmi2Component, fmi2StatusKind, fmi2Boolean*);

}  // extern "C"
