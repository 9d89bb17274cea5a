// The calls of the FMI 2.0 co-simulation interface that every bundled FMU answers alike:
// the platform and version, the experiment's start and initialisation mode, reading Real
// variables (FmuComponent::read_real), freeing an instance, and refusals of what none of them supports (String variables, FMU states,
// derivatives, asynchronous steps).
#include "envs/fmu/fmu_component.h"

namespace tcrl::envs::fmu {

fmi2Status fail(FmuComponent* c, const std::string& message) {
  if (c->callbacks.logger) {
    c->callbacks.logger(c->callbacks.componentEnvironment, c->name.c_str(), fmi2Error, "logStatusError", "%s",
                        message.c_str());
  }
  return fmi2Error;
}

}  // namespace tcrl::envs::fmu

using tcrl::envs::fmu::as_base;
using tcrl::envs::fmu::fail;

FMI2_EXPORT const char* fmi2GetTypesPlatform() { return "default"; }
FMI2_EXPORT const char* fmi2GetVersion() { return "2.0"; }
FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component, fmi2Boolean, std::size_t, const fmi2String[]) { return fmi2OK; }
FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) { delete as_base(c); }
FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real, fmi2Real start, fmi2Boolean, fmi2Real) {
  as_base(c)->time = start;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  as_base(c)->phase = tcrl::envs::fmu::Phase::initialising;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component) { return fmi2OK; }

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, fmi2Real value[]) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!as_base(c)->read_real(vr[i], value[i])) {
      return fail(as_base(c), "no Real variable has value reference " + std::to_string(vr[i]));
    }
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2String[]) {
  return n == 0 ? fmi2OK : fail(as_base(c), "no String variables");
}
FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2String[]) {
  return n == 0 ? fmi2OK : fail(as_base(c), "no String variables");
}
FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate*) { return fail(as_base(c), "no FMU state"); }
FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate) { return fail(as_base(c), "no FMU state"); }
FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate*) { return fail(as_base(c), "no FMU state"); }
FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, std::size_t*) {
  return fail(as_base(c), "no FMU state");
}
FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[], std::size_t) {
  return fail(as_base(c), "no FMU state");
}
FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], std::size_t, fmi2FMUstate*) {
  return fail(as_base(c), "no FMU state");
}
FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], std::size_t,
                                                    const fmi2ValueReference[], std::size_t, const fmi2Real[], fmi2Real[]) {
  return fail(as_base(c), "no directional derivatives");
}
FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], std::size_t,
                                                   const fmi2Integer[], const fmi2Real[]) {
  return fail(as_base(c), "no input derivatives");
}
FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], std::size_t,
                                                    const fmi2Integer[], fmi2Real[]) {
  return fail(as_base(c), "no output derivatives");
}
FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return fail(as_base(c), "steps are not asynchronous"); }
FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, fmi2StatusKind, fmi2Status*) {
  return fail(as_base(c), "steps are not asynchronous");
}
FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, fmi2StatusKind, fmi2Real*) {
  return fail(as_base(c), "steps are not asynchronous");
}
FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, fmi2StatusKind, fmi2Integer*) {
  return fail(as_base(c), "steps are not asynchronous");
}
FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component, fmi2StatusKind, fmi2Boolean* value) {
  *value = fmi2False;  // never terminates by itself
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, fmi2StatusKind, fmi2String*) {
  return fail(as_base(c), "steps are not asynchronous");
}
