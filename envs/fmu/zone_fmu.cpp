// A heat-pump-heated zone as an FMI 2.0 co-simulation FMU (zone_heat_pump.fmu, packed at
// build time with envs/fmu/zone_modelDescription.xml): the plant of a user who brings an
// FMU driven by a weather file, as envs/fmu/ZONE.md describes. Nothing in tcrl knows its
// equations; its outdoor temperature, sun, price and occupancy are inputs, set from a CSV
// by the map's [boundary]. Two thermal masses (the room's air and a heavy floor slab), a
// modulating air-to-water heat pump whose efficiency falls with the supply temperature
// and the cold, integrated in one-minute Euler steps within each communication step.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <string>

#include "envs/fmu/fmu_component.h"

namespace {

using tcrl::envs::fmu::as_base;
using tcrl::envs::fmu::fail;
using tcrl::envs::fmu::FmuComponent;

constexpr const char* kGuid = "{3d0b8e52-7a41-4c6f-b1d9-5e27a90c4f83}";

// The building (SI units): air and furniture, the floor slab, the conductances between
// them and to outdoors, the heat pump's thermal rating and where its heat and the sun go.
constexpr double kAirCapacity = 3.0e6;     // J/K
constexpr double kSlabCapacity = 3.0e7;    // J/K
constexpr double kAirToSlab = 1500.0;      // W/K
constexpr double kAirToOutside = 80.0;     // W/K: windows, ventilation
constexpr double kSlabToOutside = 120.0;   // W/K: walls, ground
constexpr double kHeatPumpMax = 6000.0;    // W thermal at full modulation
constexpr double kHeatToSlab = 0.4;        // of the heat pump's heat, into the slab
constexpr double kSolarAperture = 3.0;     // m²: W/m² of sun to W in the zone
constexpr double kSolarToSlab = 0.7;
constexpr double kOccupantGains = 300.0;   // W into the air while occupied
constexpr double kSubstep = 60.0;          // s
// The comfort band: 20-23 °C while occupied, 17-26 °C otherwise.
constexpr double kOccupiedLow = 20.0, kOccupiedHigh = 23.0, kEmptyLow = 17.0, kEmptyHigh = 26.0;

// The heat pump's coefficient of performance: a fraction of Carnot's between a supply
// that rises from 30 to 45 °C with the modulation and the outdoor air.
double cop(double modulation, double outdoor) {
  const double supply = 30.0 + 15.0 * modulation;
  return std::clamp(0.5 * (supply + 273.15) / (supply - outdoor + 5.0), 1.0, 7.0);
}

enum Ref : fmi2ValueReference {
  kZoneStart = 1, kSlabStart = 2,
  kModulation = 10, kOutdoor = 11, kSolar = 12, kPrice = 13, kOccupied = 14,
  kZone = 20, kSlab = 21, kElectric = 22, kHeat = 23, kCost = 24, kDiscomfort = 25, kEnergy = 26, kHour = 27,
};

enum class Phase { instantiated, initialising, stepping };

struct Component : FmuComponent {
  Phase phase = Phase::instantiated;
  double zone_start = 20.5, slab_start = 21.0;
  double modulation = 0, outdoor = 5, solar = 0, price = 0.25, occupied = 0;  // inputs
  double zone = 20.5, slab = 21.0;
  double time = 0;
  double electric = 0, heat = 0, cost = 0, discomfort = 0, energy = 0;  // over the last step
};

Component* as_component(fmi2Component c) { return static_cast<Component*>(as_base(c)); }

double* input(Component* c, fmi2ValueReference vr) {
  switch (vr) {
    case kModulation: return &c->modulation;
    case kOutdoor: return &c->outdoor;
    case kSolar: return &c->solar;
    case kPrice: return &c->price;
    case kOccupied: return &c->occupied;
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
    case kZone: out = c->zone; return true;
    case kSlab: out = c->slab; return true;
    case kElectric: out = c->electric; return true;
    case kHeat: out = c->heat; return true;
    case kCost: out = c->cost; return true;
    case kDiscomfort: out = c->discomfort; return true;
    case kEnergy: out = c->energy; return true;
    case kHour: out = std::fmod(c->time / 3600.0, 24.0); return true;
    default: return false;
  }
}

// One communication step of h seconds with the inputs as set.
void advance(Component* c, double h) {
  const double u = std::clamp(c->modulation, 0.0, 1.0);
  const double heat = u * kHeatPumpMax, electric = heat / cop(u, c->outdoor);
  const bool occupied = c->occupied > 0.5;
  const double low = occupied ? kOccupiedLow : kEmptyLow, high = occupied ? kOccupiedHigh : kEmptyHigh;
  const double gains = occupied ? kOccupantGains : 0.0, sun = kSolarAperture * std::max(0.0, c->solar);
  double discomfort = 0;
  for (double t = 0; t < h - 1e-9; t += kSubstep) {
    const double dt = std::min(kSubstep, h - t);
    const double to_slab = kAirToSlab * (c->zone - c->slab);
    const double air = (1 - kHeatToSlab) * heat + (1 - kSolarToSlab) * sun + gains - to_slab -
                       kAirToOutside * (c->zone - c->outdoor);
    const double slab = kHeatToSlab * heat + kSolarToSlab * sun + to_slab - kSlabToOutside * (c->slab - c->outdoor);
    c->zone += dt * air / kAirCapacity;
    c->slab += dt * slab / kSlabCapacity;
    discomfort += dt / 3600.0 * (std::max(0.0, low - c->zone) + std::max(0.0, c->zone - high));
  }
  c->heat = heat;
  c->electric = electric;
  c->energy = electric * h / 3.6e6;
  c->cost = c->energy * c->price;
  c->discomfort = discomfort;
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
  comp->zone = comp->zone_start;
  comp->slab = comp->slab_start;
  comp->electric = comp->heat = comp->cost = comp->discomfort = comp->energy = 0;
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
  advance(comp, step);
  comp->time = time + step;
  return fmi2OK;
}
