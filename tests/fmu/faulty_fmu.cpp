// A small FMI 2.0 co-simulation FMU for tcrl-fmu's tests, which fails on request: y
// integrates the input u (dy/dt = u); the parameter fault chooses what step fault_step
// does (0 nothing, 1 fmi2Discard, 2 fmi2Error, 3 crash the process, 4 end the simulation:
// fmi2Discard with fmi2Terminated, 5 overflow the stack, 6 call exit(0), 7 never return),
// each announced through the logger first; the environment variable TCRL_FAULTY_FAULT sets
// fault (at step 3) for runs that set no parameters. It can get and
// set its state, and the output inits counts the initialisations of the process. Built three
// ways: as is; with TCRL_FAULTY_NULL_INSTANCE (fmi2Instantiate returns null); with
// TCRL_FAULTY_NO_DO_STEP (no fmi2DoStep symbol).
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <new>
#include <string>

#include "clients/fmu/fmi2.h"

#define FMI2_EXPORT extern "C" __attribute__((visibility("default")))

namespace {

enum Ref : fmi2ValueReference { kFault = 1, kFaultStep = 2, kInput = 3, kOutput = 4, kSteps = 5, kInits = 6 };

int initializations = 0;  // in the process, so a restored state does not reset it

struct Component {
  fmi2CallbackFunctions callbacks;
  int fault = 0, fault_step = 5, steps = 0;
  double u = 0, y = 0;
  bool terminated = false;
};

Component* as_component(fmi2Component c) { return static_cast<Component*>(c); }

void log(Component* c, fmi2Status status, const char* message) {
  c->callbacks.logger(c->callbacks.componentEnvironment, "faulty", status, "test", "%s (step %d)", message, c->steps);
}

// Recursion far deeper than any stack: a stack overflow (its frames are kept from being
// optimised away).
__attribute__((noinline)) double recurse(Component* c, double depth) {
  volatile char frame[1024];
  frame[0] = static_cast<char>(depth);
  if (depth > 1e15) return c->y;
  return recurse(c, depth + 1) + frame[0];
}

fmi2Status unsupported(fmi2Component c) {
  log(as_component(c), fmi2Error, "not supported");
  return fmi2Error;
}

}  // namespace

FMI2_EXPORT const char* fmi2GetTypesPlatform() { return "default"; }
FMI2_EXPORT const char* fmi2GetVersion() { return "2.0"; }
FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component, fmi2Boolean, std::size_t, const fmi2String[]) { return fmi2OK; }

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type, fmi2String, fmi2String,
                                          const fmi2CallbackFunctions* callbacks, fmi2Boolean, fmi2Boolean) {
#ifdef TCRL_FAULTY_NULL_INSTANCE
  callbacks->logger(callbacks->componentEnvironment, name, fmi2Error, "test", "%s", "no licence for this model");
  return nullptr;
#else
  (void)name;
  auto* c = new (std::nothrow) Component{};
  if (c == nullptr) return nullptr;
  c->callbacks = *callbacks;
  // For runs that set no parameters (tcrl-fmu --simulate): the fault comes at step 3.
  if (const char* fault = std::getenv("TCRL_FAULTY_FAULT")) {
    c->fault = std::atoi(fault);
    c->fault_step = 3;
  }
  return c;
#endif
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) { delete as_component(c); }
FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) {
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component) { return fmi2OK; }
FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component) {
  ++initializations;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component) { return fmi2OK; }
FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
  Component* comp = as_component(c);
  const fmi2CallbackFunctions callbacks = comp->callbacks;
  *comp = Component{};
  comp->callbacks = callbacks;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, fmi2Real value[]) {
  for (std::size_t i = 0; i < n; ++i) {
    if (vr[i] == kInput) value[i] = as_component(c)->u;
    else if (vr[i] == kOutput) value[i] = as_component(c)->y;
    else return unsupported(c);
  }
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, fmi2Integer value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    if (vr[i] == kFault) value[i] = comp->fault;
    else if (vr[i] == kFaultStep) value[i] = comp->fault_step;
    else if (vr[i] == kSteps) value[i] = comp->steps;
    else if (vr[i] == kInits) value[i] = initializations;
    else return unsupported(c);
  }
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2Boolean[]) {
  return n == 0 ? fmi2OK : unsupported(c);
}
FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2String[]) {
  return n == 0 ? fmi2OK : unsupported(c);
}
FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Real value[]) {
  for (std::size_t i = 0; i < n; ++i) {
    if (vr[i] != kInput) return unsupported(c);
    as_component(c)->u = value[i];
  }
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Integer value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    if (vr[i] == kFault) comp->fault = value[i];
    else if (vr[i] == kFaultStep) comp->fault_step = value[i];
    else return unsupported(c);
  }
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2Boolean[]) {
  return n == 0 ? fmi2OK : unsupported(c);
}
FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2String[]) {
  return n == 0 ? fmi2OK : unsupported(c);
}

#ifndef TCRL_FAULTY_NO_DO_STEP
FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real, fmi2Real step, fmi2Boolean) {
  Component* comp = as_component(c);
  ++comp->steps;
  if (comp->steps == comp->fault_step) {
    switch (comp->fault) {
      case 1: log(comp, fmi2Discard, "the solver did not converge"); return fmi2Discard;
      case 2: log(comp, fmi2Error, "a table lookup went out of range"); return fmi2Error;
      case 3: log(comp, fmi2Error, "about to crash"); std::raise(SIGSEGV); break;
      case 4: log(comp, fmi2OK, "the model ends its simulation"); comp->terminated = true; comp->y += comp->u * step; return fmi2Discard;
      case 5: log(comp, fmi2Error, "about to recurse for ever"); return recurse(comp, 1.0) > 0 ? fmi2OK : fmi2Error;
      case 6: log(comp, fmi2Error, "about to exit"); std::exit(0);
      case 7: log(comp, fmi2Error, "about to hang"); for (;;) ::pause();
      default: break;
    }
  }
  comp->y += comp->u * step;
  return fmi2OK;
}
#endif

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, fmi2StatusKind kind, fmi2Boolean* value) {
  if (kind != fmi2Terminated) return unsupported(c);
  *value = as_component(c)->terminated ? fmi2True : fmi2False;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
  *state = new (std::nothrow) Component(*as_component(c));
  return *state != nullptr ? fmi2OK : fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
  *as_component(c) = *static_cast<Component*>(state);
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component, fmi2FMUstate* state) {
  delete static_cast<Component*>(*state);
  *state = nullptr;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c); }
FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, fmi2StatusKind, fmi2Status*) { return unsupported(c); }
FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, fmi2StatusKind, fmi2Real*) { return unsupported(c); }
FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, fmi2StatusKind, fmi2Integer*) { return unsupported(c); }
FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, fmi2StatusKind, fmi2String*) { return unsupported(c); }
