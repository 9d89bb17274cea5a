// The cooling plant of envs/cooling.h as an FMI 2.0 co-simulation FMU (cooling_plant.fmu,
// packed at build time with envs/fmu/modelDescription.xml; the calls all bundled FMUs
// answer alike are envs/fmu/fmi2_common.cpp's): the test FMU tcrl-fmu is checked
// against tcrl-cooling with, and the demo's FMU. One communication step is the plant's
// 15 minutes (900 s); the seed parameter seeds the plant as CoolingPlant::reset(seed) does.
// The set-point input takes the paper's factors (0.95 ... 1.05) and refuses other values
// with fmi2Error and a logged message, as an FMU refuses a bad input.
#include <cmath>
#include <string>

#include "envs/cooling.h"
#include "envs/fmu/fmu_component.h"

namespace {

using tcrl::envs::CoolingPlant;
using tcrl::envs::fmu::as_base;
using tcrl::envs::fmu::fail;
using tcrl::envs::fmu::FmuComponent;
using tcrl::envs::fmu::Phase;

constexpr const char* kGuid = "{6f1c2a3e-5b7d-4e29-9a61-2c0d8e4b7f10}";
constexpr double kStepSeconds = CoolingPlant::kStepHours * 3600.0;

enum Ref : fmi2ValueReference {
  kSeed = 1,
  kSetpointFactor = 10, kValve1 = 11, kValve2 = 12,
  kZone1 = 20, kZone2 = 21, kLoad1 = 22, kLoad2 = 23, kPrice = 24, kHourSin = 25, kHourCos = 26,
  kElectric = 27, kEnergy = 28, kCost = 29, kViolation = 30, kReward = 31,
};

struct Component : FmuComponent {
  int seed = 0;
  double setpoint_factor = 1.0, valve[2] = {0.0, 0.0};
  CoolingPlant plant;
  double reward = 0;
  bool read_real(fmi2ValueReference vr, double& out) const override;
};

Component* as_component(fmi2Component c) { return static_cast<Component*>(as_base(c)); }

int setpoint_index(double factor) {
  for (int k = 0; k < CoolingPlant::kSetpoints; ++k) {
    if (std::fabs(factor - CoolingPlant::kSetpointFactors[k]) < 1e-9) return k;
  }
  return -1;
}


bool Component::read_real(fmi2ValueReference vr, double& out) const {
  const auto obs = plant.observation();
  const auto& cost = plant.last_cost();
  switch (vr) {
    case kSetpointFactor: out = setpoint_factor; return true;
    case kValve1: out = valve[0]; return true;
    case kValve2: out = valve[1]; return true;
    case kZone1: case kZone2: case kLoad1: case kLoad2: case kPrice: case kHourSin: case kHourCos:
      out = obs[vr - kZone1];
      return true;
    case kElectric: out = cost.energy_kwh / CoolingPlant::kStepHours; return true;
    case kEnergy: out = cost.energy_kwh; return true;
    case kCost: out = cost.cost; return true;
    case kViolation: out = cost.violation_kh; return true;
    case kReward: out = reward; return true;
    default: return false;
  }
}

}  // namespace

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String,
                                          const fmi2CallbackFunctions* callbacks, fmi2Boolean, fmi2Boolean) {
  return tcrl::envs::fmu::instantiate<Component>("cooling_plant", kGuid, name, type, guid, callbacks);
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Component* comp = as_component(c);
  comp->plant.reset(static_cast<std::uint64_t>(comp->seed));
  comp->reward = 0;
  comp->phase = Phase::stepping;
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
  tcrl::envs::fmu::reset(as_component(c));
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, fmi2Integer value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    if (vr[i] != kSeed) return fail(comp, "no Integer variable has value reference " + std::to_string(vr[i]));
    value[i] = comp->seed;
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference[], std::size_t n, fmi2Boolean[]) {
  return n == 0 ? fmi2OK : fail(as_component(c), "cooling_plant has no Boolean variables");
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Real value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    switch (vr[i]) {
      case kSetpointFactor: comp->setpoint_factor = value[i]; break;
      case kValve1: comp->valve[0] = value[i]; break;
      case kValve2: comp->valve[1] = value[i]; break;
      default: return fail(comp, "value reference " + std::to_string(vr[i]) + " is not a Real input");
    }
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, const fmi2Integer value[]) {
  Component* comp = as_component(c);
  for (std::size_t i = 0; i < n; ++i) {
    if (vr[i] != kSeed) return fail(comp, "value reference " + std::to_string(vr[i]) + " is not an Integer parameter");
    if (comp->phase == Phase::stepping) return fail(comp, "seed is a fixed parameter: set it before initialisation");
    comp->seed = value[i];
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference[], std::size_t n, const fmi2Boolean[]) {
  return n == 0 ? fmi2OK : fail(as_component(c), "cooling_plant has no Boolean variables");
}

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real time, fmi2Real step, fmi2Boolean) {
  Component* comp = as_component(c);
  if (comp->phase != Phase::stepping) return fail(comp, "fmi2DoStep before initialisation");
  if (std::fabs(step - kStepSeconds) > 1e-6) {
    return fail(comp, "cooling_plant steps 900 s at a time, not " + std::to_string(step) + " s");
  }
  const int k = setpoint_index(comp->setpoint_factor);
  if (k < 0) {
    return fail(comp, "setpoint_factor " + std::to_string(comp->setpoint_factor) +
                          " is none of 0.95, 0.975, 1.0, 1.025, 1.05");
  }
  CoolingPlant::Action action;
  action.setpoint = k;
  action.valve = {comp->valve[0], comp->valve[1]};
  comp->reward = comp->plant.step(action).reward;
  comp->time = time + step;
  return fmi2OK;
}
