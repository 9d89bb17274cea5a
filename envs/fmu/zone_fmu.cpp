// A heat-pump-heated zone as an FMI 2.0 co-simulation FMU (zone_heat_pump.fmu, packed at
// build time with envs/fmu/zone_modelDescription.xml): the plant of a user who brings an
// FMU driven by a weather file, as envs/fmu/ZONE.md describes. The server and the clients
// know nothing of its equations (envs/fmu/zone_model.h's; only bench/'s oracle plans with
// them); its outdoor temperature, sun, price and occupancy are inputs, set from a CSV by
// the map's [boundary].
#include <cmath>
#include <string>

#include "envs/fmu/fmu_component.h"
#include "envs/fmu/zone_model.h"

namespace {

using tcrl::envs::fmu::as_base;
using tcrl::envs::fmu::fail;
using tcrl::envs::fmu::FmuComponent;
using tcrl::envs::fmu::Phase;
namespace zone = tcrl::envs::zone;

constexpr const char* kGuid = "{3d0b8e52-7a41-4c6f-b1d9-5e27a90c4f83}";

enum Ref : fmi2ValueReference {
  kZoneStart = 1, kSlabStart = 2,
  kModulation = 10, kOutdoor = 11, kSolar = 12, kPrice = 13, kOccupied = 14,
  kZone = 20, kSlab = 21, kElectric = 22, kHeat = 23, kCost = 24, kDiscomfort = 25, kEnergy = 26, kHour = 27,
};

struct Component : FmuComponent {
  double zone_start = 20.5, slab_start = 21.0;
  zone::ZoneInputs in;
  zone::ZoneState state;
  zone::ZoneStep last;  // over the last step
  bool read_real(fmi2ValueReference vr, double& out) const override;
};

Component* as_component(fmi2Component c) { return static_cast<Component*>(as_base(c)); }

// The input with this value reference (const for a const component); null for none.
template <class C>
auto input(C& c, fmi2ValueReference vr) -> decltype(&c.in.modulation) {
  switch (vr) {
    case kModulation: return &c.in.modulation;
    case kOutdoor: return &c.in.outdoor;
    case kSolar: return &c.in.solar;
    case kPrice: return &c.in.price;
    case kOccupied: return &c.in.occupied;
    default: return nullptr;
  }
}

bool Component::read_real(fmi2ValueReference vr, double& out) const {
  if (const double* in = input(*this, vr)) {
    out = *in;
    return true;
  }
  switch (vr) {
    case kZoneStart: out = zone_start; return true;
    case kSlabStart: out = slab_start; return true;
    case kZone: out = state.zone; return true;
    case kSlab: out = state.slab; return true;
    case kElectric: out = last.electric; return true;
    case kHeat: out = last.heat; return true;
    case kCost: out = last.cost; return true;
    case kDiscomfort: out = last.discomfort; return true;
    case kEnergy: out = last.energy; return true;
    case kHour: out = std::fmod(time / 3600.0, 24.0); return true;
    default: return false;
  }
}


}  // namespace

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String,
                                          const fmi2CallbackFunctions* callbacks, fmi2Boolean, fmi2Boolean) {
  return tcrl::envs::fmu::instantiate<Component>("zone_heat_pump", kGuid, name, type, guid, callbacks);
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Component* comp = as_component(c);
  comp->state = {comp->zone_start, comp->slab_start};
  comp->last = {};
  comp->phase = Phase::stepping;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
  tcrl::envs::fmu::reset(as_component(c));
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Real value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(value[i])) return fail(comp, "value reference " + std::to_string(vr[i]) + " set to a non-finite value");
    if (double* in = input(*comp, vr[i])) {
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
