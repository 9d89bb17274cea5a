// What every bundled FMU's instance holds for the calls of the FMI 2.0 co-simulation
// interface that are the same for all of them (envs/fmu/fmi2_common.cpp): the importer's
// callbacks and the instance's name, to log a refused call. Each FMU's own component
// derives from it, and its fmi2Component points at this base.
#pragma once

#include <string>

#include "clients/fmu/fmi2.h"

#define FMI2_EXPORT extern "C" __attribute__((visibility("default")))

namespace tcrl::envs::fmu {

struct FmuComponent {
  fmi2CallbackFunctions callbacks{};
  std::string name;
  virtual ~FmuComponent() = default;
};

inline FmuComponent* as_base(fmi2Component c) { return static_cast<FmuComponent*>(c); }

// Logs message as an error through the importer's logger; returns fmi2Error.
fmi2Status fail(FmuComponent* c, const std::string& message);

}  // namespace tcrl::envs::fmu
