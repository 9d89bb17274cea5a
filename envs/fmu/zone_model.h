// The heat-pump zone's equations (envs/fmu/ZONE.md): two thermal masses, the room's air and
// a heavy floor slab, heated by a modulating air-to-water heat pump whose efficiency falls
// with the supply temperature and the cold, integrated in one-minute Euler steps. The zone
// FMU (envs/fmu/zone_fmu.cpp) runs them; bench/'s oracle plans with them, as an MPC with the
// plant's exact equations would. Header-only: the FMU is a module of its own.
#pragma once

#include <algorithm>
#include <cmath>

namespace tcrl::envs::zone {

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

// The heat pump's coefficient of performance: a fraction of Carnot's between a supply that
// rises from 30 to 45 °C with the modulation and the outdoor air.
inline double cop(double modulation, double outdoor) {
  const double supply = 30.0 + 15.0 * modulation;
  return std::clamp(0.5 * (supply + 273.15) / (supply - outdoor + 5.0), 1.0, 7.0);
}

// What the zone receives over a step: the modulation (clamped to [0, 1]) and the boundary.
struct ZoneInputs {
  double modulation = 0, outdoor = 5, solar = 0, price = 0.25, occupied = 0;
};

struct ZoneState {
  double zone = 20.5, slab = 21.0;  // °C
};

// Over one step: mean powers (W), the energy (kWh), its cost (€) and the kelvin-hours
// outside the band of the step's occupancy.
struct ZoneStep {
  double heat = 0, electric = 0, energy = 0, cost = 0, discomfort = 0;
};

// Advances state by h seconds with the inputs held.
inline ZoneStep advance_zone(ZoneState& state, const ZoneInputs& in, double h) {
  const double u = std::clamp(in.modulation, 0.0, 1.0);
  ZoneStep step;
  step.heat = u * kHeatPumpMax;
  step.electric = step.heat / cop(u, in.outdoor);
  const bool occupied = in.occupied > 0.5;
  const double low = occupied ? kOccupiedLow : kEmptyLow, high = occupied ? kOccupiedHigh : kEmptyHigh;
  const double gains = occupied ? kOccupantGains : 0.0, sun = kSolarAperture * std::max(0.0, in.solar);
  for (double t = 0; t < h - 1e-9; t += kSubstep) {
    const double dt = std::min(kSubstep, h - t);
    const double to_slab = kAirToSlab * (state.zone - state.slab);
    const double air = (1 - kHeatToSlab) * step.heat + (1 - kSolarToSlab) * sun + gains - to_slab -
                       kAirToOutside * (state.zone - in.outdoor);
    const double slab = kHeatToSlab * step.heat + kSolarToSlab * sun + to_slab - kSlabToOutside * (state.slab - in.outdoor);
    state.zone += dt * air / kAirCapacity;
    state.slab += dt * slab / kSlabCapacity;
    step.discomfort += dt / 3600.0 * (std::max(0.0, low - state.zone) + std::max(0.0, state.zone - high));
  }
  step.energy = step.electric * h / 3.6e6;
  step.cost = step.energy * in.price;
  return step;
}

}  // namespace tcrl::envs::zone
