// A heat-pump-heated zone as an FMI 2.0 co-simulation FMU (zone_heat_pump.fmu, packed at
// build time with envs/fmu/zone_modelDescription.xml): the plant of a user who brings an
// FMU driven by a weather file, as envs/fmu/ZONE.md describes. The server and the clients
// know nothing of its equations (envs/fmu/zone_model.h's; only bench/'s oracle plans with
// them); its outdoor temperature, sun, price and occupancy are inputs, set from a CSV by
// the map's [boundary].
#include <cmath>
#include <cstring>
#include <new>
#include <string>

#include "envs/fmu/fmu_component.h"
#include "envs/fmu/zone_model.h"

namespace {

using tcrl::envs::fmu::as_base;
using tcrl::envs::fmu::fail;
using tcrl::envs::fmu::FmuComponent;
namespace zone = tcrl::envs::zone;

constexpr const char* kGuid = "{3d0b8e52-7a41-4c6f-b1d9-5e27a90c4f83}";

enum Ref : fmi2ValueReference {
  kZoneStart = 1, kSlabStart = 2,
  kModulation = 10, kOutdoor = 11, kSolar = 12, kPrice = 13, kOccupied = 14,
  kZone = 20, kSlab = 21, kElectric = 22, kHeat = 23, kCost = 24, kDiscomfort = 25, kEnergy = 26, kHour = 27,
};

enum class Phase { instantiated, initialising, stepping };

struct Component : FmuComponent {
  Phase phase = Phase::instantiated;
  double zone_start = 20.5, slab_start = 21.0;
  zone::ZoneInputs in;
  zone::ZoneState state;
  double time = 0;
  zone::ZoneStep last;  // over the last step
};

Component* as_component(fmi2Component c) { return static_cast<Component*>(as_base(c)); }

double* input(Component* c, fmi2ValueReference vr) {
  switch (vr) {
    case kModulation: return &c->in.modulation;
    case kOutdoor: return &c->in.outdoor;
    case kSolar: return &c->in.solar;
    case kPrice: return &c->in.price;
    case kOccupied: return &c->in.occupied;
    default: return nullptr;
  }
}

bool read_real(Component* c, fmi2ValueReference vr, double& out) {
  if (const double* in = input(c, vr)) {
    out = *in;
    return true;
  }
  switch (vr) {
    case kZoneStart: out = c->zone_start; return true;
    case kSlabStart: out = c->slab_start; return true;
    case kZone: out = c->state.zone; return true;
    case kSlab: out = c->state.slab; return true;
    case kElectric: out = c->last.electric; return true;
    case kHeat: out = c->last.heat; return true;
    case kCost: out = c->last.cost; return true;
    case kDiscomfort: out = c->last.discomfort; return true;
    case kEnergy: out = c->last.energy; return true;
    case kHour: out = std::fmod(c->time / 3600.0, 24.0); return true;
    default: return false;
  }
}

}  // namespace

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String,
                                          const fmi2CallbackFunctions* callbacks, fmi2Boolean, fmi2Boolean) {
  if (callbacks == nullptr) return nullptr;
  auto log = [&](const char* message) {
    if (callbacks->logger) callbacks->logger(callbacks->componentEnvironment, name, fmi2Error, "logStatusError", "%s", message);
  };
  if (type != fmi2CoSimulation) {
    log("zone_heat_pump is a co-simulation FMU only");
    return nullptr;
  }
  if (guid == nullptr || std::strcmp(guid, kGuid) != 0) {
    log("the GUID does not match this binary's modelDescription.xml");
    return nullptr;
  }
  auto* c = new (std::nothrow) Component{};
  if (c == nullptr) return nullptr;
  c->callbacks = *callbacks;
  c->name = name ? name : "zone_heat_pump";
  return static_cast<FmuComponent*>(c);
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real, fmi2Real start, fmi2Boolean, fmi2Real) {
  as_component(c)->time = start;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  as_component(c)->phase = Phase::initialising;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Component* comp = as_component(c);
  comp->state = {comp->zone_start, comp->slab_start};
  comp->last = {};
  comp->phase = Phase::stepping;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
  Component* comp = as_component(c);
  const fmi2CallbackFunctions callbacks = comp->callbacks;
  const std::string name = comp->name;
  *comp = Component{};
  comp->callbacks = callbacks;
  comp->name = name;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, fmi2Real value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    if (!read_real(comp, vr[i], value[i])) return fail(comp, "no Real variable has value reference " + std::to_string(vr[i]));
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Real value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(value[i])) return fail(comp, "value reference " + std::to_string(vr[i]) + " set to a non-finite value");
    if (double* in = input(comp, vr[i])) {
      *in = value[i];
    } else if (vr[i] == kZoneStart || vr[i] == kSlabStart) {
      if (comp->phase == Phase::stepping) return fail(comp, "the start temperatures are set before initialisation");
      (vr[i] == kZoneStart ? comp->zone_start : comp->slab_start) = value[i];
    } else {
      return fail(comp, "value reference " + std::to_string(vr[i]) + " is not a Real input or parameter");
    }
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2Integer[]) {
  return n == 0 ? fmi2OK : fail(as_component(c), "zone_heat_pump has no Integer variables");
}
FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2Integer[]) {
  return n == 0 ? fmi2OK : fail(as_component(c), "zone_heat_pump has no Integer variables");
}
FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2Boolean[]) {
  return n == 0 ? fmi2OK : fail(as_component(c), "zone_heat_pump has no Boolean variables");
}
FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2Boolean[]) {
  return n == 0 ? fmi2OK : fail(as_component(c), "zone_heat_pump has no Boolean variables");
}

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real time, fmi2Real step, fmi2Boolean) {
  Component* comp = as_component(c);
  if (comp->phase != Phase::stepping) return fail(comp, "fmi2DoStep before initialisation");
  if (!(step > 0)) return fail(comp, "a communication step must be positive");
  comp->last = zone::advance_zone(comp->state, comp->in, step);
  comp->time = time + step;
  return fmi2OK;
}
