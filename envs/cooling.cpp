#include "envs/cooling.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tcrl::envs {
namespace {

// envs/COOLING.md explains each constant.
constexpr double kDtHours = CoolingPlant::kStepHours;
constexpr double kNominalSupply = 10.0;        // °C at factor 1.0
constexpr double kSupplySpan = 80.0;           // °C per unit of factor: 0.95..1.05 -> 6..14 °C
constexpr double kUa[CoolingPlant::kSites] = {6.0, 4.0};          // kW/K at a fully open valve
constexpr double kCapacity[CoolingPlant::kSites] = {60.0, 40.0};  // kWh/K of zone thermal mass
constexpr double kBaseLoad[CoolingPlant::kSites] = {15.0, 10.0};  // kW
constexpr double kPeakLoad[CoolingPlant::kSites] = {35.0, 25.0};  // kW on top of the base at mid-day
constexpr double kNoiseSigma = 1.5;            // kW
constexpr double kPumpPower = 2.0;             // kW per site at a fully open valve (cube law)
// The chiller: a fixed fraction of the Carnot COP between the evaporator (the supply
// temperature less an approach) and an air-cooled condenser.
constexpr double kSecondLawEfficiency = 0.5;
constexpr double kEvaporatorApproach = 3.0;    // K below the supply temperature
constexpr double kCondensing = 40.0;           // °C
constexpr double kKelvin = 273.15;

double hour_of(double step) { return std::fmod(step, CoolingPlant::kStepsPerDay) * kDtHours; }

}  // namespace

double CoolingPlant::supply_temperature(int k) { return kNominalSupply + kSupplySpan * (kSetpointFactors[k] - 1.0); }

double CoolingPlant::chiller_cop(double supply) {
  const double evaporating = supply - kEvaporatorApproach + kKelvin;
  return kSecondLawEfficiency * evaporating / (kCondensing + kKelvin - evaporating);
}

CoolingPlant::Obs CoolingPlant::reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.seed(*seed);
  std::uniform_real_distribution<double> start(21.5, 23.5);
  const double t1 = start(rng_), t2 = start(rng_);
  set_state({t1, t2, 0.0, 0.0, 0.0});
  return observation();
}

void CoolingPlant::set_state(const State& state) {
  state_ = state;
  steps_ = 0;
  last_ = {};
}

double CoolingPlant::load(int site) const {
  const double h = hour_of(state_[2]);
  const double occupied = std::max(0.0, std::sin(std::numbers::pi * (h - 7.0) / 12.0));
  return std::max(0.0, kBaseLoad[site] + kPeakLoad[site] * occupied + state_[3 + site]);
}

double CoolingPlant::price() const {
  const double h = hour_of(state_[2]);
  if (h < 6.0 || h >= 22.0) return 0.12;
  if (h >= 17.0 && h < 20.0) return 0.40;
  return 0.24;
}

CoolingPlant::Obs CoolingPlant::observation() const {
  const double angle = 2.0 * std::numbers::pi * hour_of(state_[2]) / 24.0;
  return {state_[0], state_[1], load(0), load(1), price(), std::sin(angle), std::cos(angle)};
}

std::vector<CoolingPlant::Obs> CoolingPlant::expected_observations() const {
  State ahead_state = state_;
  std::vector<Obs> out;
  CoolingPlant ahead;
  for (int t = elapsed_steps(); t < kStepsPerDay; ++t) {
    ahead.set_state(ahead_state);
    out.push_back(ahead.observation());
    ahead_state[2] += 1.0;
    ahead_state[3] *= kLoadNoiseDecay;
    ahead_state[4] *= kLoadNoiseDecay;
  }
  return out;
}

CoolingPlant::SiteStep CoolingPlant::site_step(int site, double zone, double load_kw, double supply, double valve) {
  const double opening = (std::clamp(valve, -1.0, 1.0) + 1.0) / 2.0;
  const double cooling = opening * kUa[site] * std::max(0.0, zone - supply);  // kW
  SiteStep out;
  out.next_zone = zone + (load_kw - cooling) * kDtHours / kCapacity[site];
  out.electric_kw = cooling / chiller_cop(supply) + kPumpPower * opening * opening * opening;
  out.violation_k = comfort_violation(out.next_zone);
  return out;
}

StepResult<CoolingPlant::kObsDim> CoolingPlant::step(const Action& action) {
  const double supply = supply_temperature(std::clamp(action.setpoint, 0, kSetpoints - 1));
  double electric_kw = 0.0, violation_k = 0.0;
  for (int i = 0; i < kSites; ++i) {
    const SiteStep site = site_step(i, state_[i], load(i), supply, action.valve[i]);
    state_[i] = site.next_zone;
    electric_kw += site.electric_kw;
    violation_k += site.violation_k;
  }
  last_.energy_kwh = electric_kw * kDtHours;
  last_.cost = last_.energy_kwh * price();
  last_.violation_kh = violation_k * kDtHours;
  // The next step's load noise, and the clock.
  std::normal_distribution<double> noise(0.0, kNoiseSigma);
  for (int i = 0; i < kSites; ++i) state_[3 + i] = kLoadNoiseDecay * state_[3 + i] + noise(rng_);
  state_[2] += 1.0;
  ++steps_;
  StepResult<kObsDim> r;
  r.obs = observation();
  r.reward = -(last_.cost + kComfortPrice * last_.violation_kh);
  r.truncated = steps_ >= kMaxEpisodeSteps;
  return r;
}

CoolingPlant::Action cooling_baseline(const std::vector<double>& obs) {
  CoolingPlant::Action a;
  const double t1 = obs.at(0), t2 = obs.at(1), price = obs.at(4);
  for (int i = 0; i < CoolingPlant::kSites; ++i) {
    const double opening = std::clamp((obs[i] - 21.5) / 2.0, 0.0, 1.0);
    a.valve[i] = 2.0 * opening - 1.0;
  }
  a.setpoint = 2;
  if (std::max(t1, t2) > 23.5) {
    a.setpoint = 1;
  } else if (price >= 0.40 && std::max(t1, t2) < 22.5) {
    a.setpoint = 3;
  }
  return a;
}

}  // namespace tcrl::envs
