#include "envs/heating.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tcrl::envs {
namespace {

// envs/HEATING.md explains each constant.
constexpr double kDt = HeatingPlant::kStepHours;
constexpr double kZoneCapacity = 2000.0;   // Wh/K: the zone's air and furnishings
constexpr double kSlabCapacity = 15000.0;  // Wh/K: the floor slab
constexpr double kLoss = 250.0;            // W/K from the zone to outdoors
constexpr double kCoupling = 800.0;        // W/K between the zone and the slab
constexpr double kHeatPerLevel = 3667.0;   // W of heat per compressor stage (11 kW at 3)
constexpr double kSupplyAtZero = 30.0;     // °C supply water, and what each stage adds
constexpr double kSupplyPerLevel = 6.0;
constexpr double kSecondLawEfficiency = 0.45;
constexpr double kMaxCop = 6.0;
constexpr double kFanPower = 200.0;        // W with all the heat through the fan coil
constexpr double kKelvin = 273.15;
constexpr double kOccupiedGains = 1500.0, kEmptyGains = 200.0;  // W of people, lights and equipment
constexpr double kOutdoorSwing = 4.0;      // K around the day's mean, warmest at 15:00
constexpr double kNoiseSigma = 0.3;       // K: the AR(1) outdoor noise per step

double hour_of(double step) { return std::fmod(step, HeatingPlant::kStepsPerDay) * kDt; }
bool occupied_at(double hour) { return hour >= 7.0 && hour < 19.0; }

}  // namespace

double HeatingPlant::cop(double level, double outdoor) {
  const double supply = kSupplyAtZero + kSupplyPerLevel * level;
  return std::min(kMaxCop, kSecondLawEfficiency * (supply + kKelvin) / std::max(5.0, supply - outdoor));
}

std::array<double, 2> HeatingPlant::comfort_band(bool occupied) {
  return occupied ? std::array<double, 2>{20.0, 23.5} : std::array<double, 2>{16.0, 26.0};
}

HeatingPlant::Obs HeatingPlant::reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.seed(*seed);
  std::uniform_real_distribution<double> day_mean(-6.0, 8.0), solar(0.0, HeatingPlant::kMaxSolarPeak), zone(17.0, 20.0);
  const double mean = day_mean(rng_), sun = solar(rng_), t = zone(rng_);
  set_state({t, t + 1.0, 0.0, mean, 0.0, sun});
  return observation();
}

void HeatingPlant::set_state(const State& state) {
  state_ = state;
  steps_ = 0;
  energy_today_wh_ = 0.0;
  last_electric_w_ = 0.0;
  last_ = {};
}

HeatingPlant::Inputs HeatingPlant::inputs() const {
  const double h = hour_of(state_[2]);
  Inputs in;
  in.outdoor = state_[3] + kOutdoorSwing * std::cos(2.0 * std::numbers::pi * (h - 15.0) / 24.0) + state_[4];
  in.solar_w = state_[5] * std::max(0.0, std::sin(std::numbers::pi * (h - kSunrise) / (kSunset - kSunrise))) *
                (h >= kSunrise && h <= kSunset);
  in.occupied = occupied_at(h);
  in.internal_w = in.occupied ? kOccupiedGains : kEmptyGains;
  in.price = (h < 6.0 || h >= 22.0) ? 18.0 : (h >= 17.0 && h < 20.0) ? 48.0 : 32.0;
  return in;
}

HeatingPlant::Transition HeatingPlant::advance(double zone, double slab, const Inputs& in, const Action& action) {
  const double level = std::clamp(action.level, 0.0, kMaxLevel);
  const double to_slab = (std::clamp(action.split, -1.0, 1.0) + 1.0) / 2.0;
  const double heat = kHeatPerLevel * level;
  const double fan = level > 0.0 ? kFanPower * (1.0 - to_slab) : 0.0;
  Transition out;
  out.electric_w = (heat > 0.0 ? heat / cop(level, in.outdoor) : 0.0) + fan;
  const double zone_flow = kLoss * (in.outdoor - zone) + kCoupling * (slab - zone) + (1.0 - to_slab) * heat +
                           in.internal_w + 0.5 * in.solar_w;
  const double slab_flow = kCoupling * (zone - slab) + to_slab * heat + 0.5 * in.solar_w;
  out.zone = zone + zone_flow * kDt / kZoneCapacity;
  out.slab = slab + slab_flow * kDt / kSlabCapacity;
  const auto band = comfort_band(in.occupied);
  out.violation_k = std::max(0.0, band[0] - out.zone) + std::max(0.0, out.zone - band[1]);
  return out;
}

HeatingPlant::Obs HeatingPlant::observation() const {
  const Inputs in = inputs();
  const double angle = 2.0 * std::numbers::pi * hour_of(state_[2]) / 24.0;
  return {state_[0], state_[1], in.outdoor, last_electric_w_, energy_today_wh_, in.price,
          std::sin(angle), std::cos(angle), in.occupied ? 1.0 : 0.0};
}

std::vector<HeatingPlant::Obs> HeatingPlant::expected_observations() const {
  HeatingPlant ahead;
  State ahead_state = state_;
  std::vector<Obs> out;
  const Obs now = observation();
  for (int t = elapsed_steps(); t < kStepsPerDay; ++t) {
    ahead.set_state(ahead_state);
    Obs expected = ahead.observation();
    for (int c : {0, 1, 3, 4}) expected[c] = now[c];
    out.push_back(expected);
    ahead_state[2] += 1.0;
    ahead_state[4] *= kOutdoorNoiseDecay;
  }
  return out;
}

StepResult<HeatingPlant::kObsDim> HeatingPlant::step(const Action& action) {
  const Inputs in = inputs();
  const Transition t = advance(state_[0], state_[1], in, action);
  state_[0] = t.zone;
  state_[1] = t.slab;
  last_electric_w_ = t.electric_w;
  energy_today_wh_ += t.electric_w * kDt;
  last_.energy_kwh = t.electric_w * kDt / 1000.0;
  last_.cost = last_.energy_kwh * in.price;
  last_.violation_kh = t.violation_k * kDt;
  std::normal_distribution<double> noise(0.0, kNoiseSigma);
  state_[4] = kOutdoorNoiseDecay * state_[4] + noise(rng_);
  state_[2] += 1.0;
  ++steps_;
  StepResult<kObsDim> r;
  r.obs = observation();
  r.reward = -(last_.cost + kComfortPrice * last_.violation_kh);
  r.truncated = steps_ >= kMaxEpisodeSteps;
  return r;
}

HeatingPlant::Action heating_baseline(const std::vector<double>& obs) {
  const double setpoint = obs.at(8) > 0.5 ? 21.0 : 17.0;
  return {std::clamp(std::ceil(setpoint - obs.at(0)), 0.0, HeatingPlant::kMaxLevel), 0.0};
}

}  // namespace tcrl::envs
