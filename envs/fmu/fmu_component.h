// What every bundled FMU's instance holds for the calls of the FMI 2.0 co-simulation
// interface that are the same for all of them (envs/fmu/fmi2_common.cpp): the importer's
// callbacks and the instance's name, to log a refused call, its phase and its time. Each
// FMU's own component derives from it, and its fmi2Component points at this base.
#pragma once

#include <cstring>
#include <new>
#include <string>

#include "clients/fmu/fmi2.h"

#define FMI2_EXPORT extern "C" __attribute__((visibility("default")))

namespace tcrl::envs::fmu {

enum class Phase { instantiated, initialising, stepping };

struct FmuComponent {
  fmi2CallbackFunctions callbacks{};
  std::string name;
  Phase phase = Phase::instantiated;
  double time = 0;  // fmi2SetupExperiment's start, then each step's end
  virtual ~FmuComponent() = default;
  // The Real variable with this value reference; false when there is none.
  virtual bool read_real(fmi2ValueReference vr, double& out) const = 0;
};

inline FmuComponent* as_base(fmi2Component c) { return static_cast<FmuComponent*>(c); }

// Logs message as an error through the importer's logger; returns fmi2Error.
fmi2Status fail(FmuComponent* c, const std::string& message);

// fmi2Instantiate for a model whose component is Component: a co-simulation instance of
// this GUID only (anything else is logged and refused with null).
template <class Component>
fmi2Component instantiate(const char* model, const char* model_guid, fmi2String name, fmi2Type type, fmi2String guid,
                          const fmi2CallbackFunctions* callbacks) {
  if (callbacks == nullptr) return nullptr;
  auto log = [&](const std::string& message) {
    if (callbacks->logger) callbacks->logger(callbacks->componentEnvironment, name, fmi2Error, "logStatusError", "%s", message.c_str());
  };
  if (type != fmi2CoSimulation) {
    log(std::string(model) + " is a co-simulation FMU only");
    return nullptr;
  }
  if (guid == nullptr || std::strcmp(guid, model_guid) != 0) {
    log("the GUID does not match this binary's modelDescription.xml");
    return nullptr;
  }
  auto* c = new (std::nothrow) Component{};
  if (c == nullptr) return nullptr;
  c->callbacks = *callbacks;
  c->name = name ? name : model;
  return static_cast<FmuComponent*>(c);
}

// fmi2Reset: the component as instantiated, its callbacks and name kept.
template <class Component>
void reset(Component* c) {
  const fmi2CallbackFunctions callbacks = c->callbacks;
  const std::string name = c->name;
  *c = Component{};
  c->callbacks = callbacks;
  c->name = name;
}

}  // namespace tcrl::envs::fmu
