// A small cooling supply network, in the spirit of load shifting in a cooling supply
// system (Schreiber et al. 2020, the paper's reference [11]): one chiller with a discrete
// supply-temperature set-point feeds two consumer sites through valves; each site's zone
// has its own thermal inertia and a daily cooling load with seeded noise; electricity is
// priced by the hour. envs/COOLING.md gives the equations and units. Double precision,
// seeded, with an exact-state setter like the other envs.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "envs/step_result.h"

namespace tcrl::envs {

class CoolingPlant {
 public:
  static constexpr int kSites = 2;
  static constexpr int kSetpoints = 5;
  // The paper's set-point list, factors of the nominal supply temperature.
  static constexpr std::array<double, kSetpoints> kSetpointFactors = {0.95, 0.975, 1.0, 1.025, 1.05};
  static constexpr int kObsDim = 7;            // T_1, T_2 (°C), load_1, load_2 (kW), price (€/kWh), sin, cos of the hour
  static constexpr int kStepsPerDay = 96;      // 15-minute steps
  static constexpr int kMaxEpisodeSteps = kStepsPerDay;
  static constexpr int kStateDim = 5;          // T_1, T_2, step of the day, load noise 1 and 2
  static constexpr double kLoadNoiseDecay = 0.9;  // each site's load noise decays so a step (AR(1))
  using Obs = std::array<double, kObsDim>;
  using State = std::array<double, kStateDim>;

  struct Action {
    int setpoint = 2;                        // index into kSetpointFactors
    std::array<double, kSites> valve{};      // each in [-1, 1]: opening (v + 1) / 2
  };
  // What one step cost, for reports: energy in kWh, its cost in €, comfort violation in K·h.
  struct StepCost {
    double energy_kwh = 0, cost = 0, violation_kh = 0;
  };
  // One site over one step, given its zone temperature (°C), its load (kW, noise
  // included), the supply temperature (°C) and its valve action in [-1, 1].
  struct SiteStep {
    double next_zone = 0;    // °C after the step
    double electric_kw = 0;  // the chiller's share for this site's cooling, and its pump
    double violation_k = 0;  // how far next_zone is outside the comfort band (K)
  };
  static constexpr double kStepHours = 0.25;
  static constexpr double kComfortPrice = 4.0;  // € per K·h outside the comfort band
  static constexpr double kComfortLow = 21.0, kComfortHigh = 24.0;  // °C, the band

  Obs reset(std::optional<std::uint64_t> seed = std::nullopt);
  void set_state(const State& state);
  StepResult<kObsDim> step(const Action& action);
  Obs observation() const;
  // What a forecast says the observations from the current step to the day's end will be,
  // the current one first: the loads' daily profile with the deviation seen now decaying as
  // the load noise does, the tariff and the hour. Its zone temperatures are the current
  // ones throughout: a forecast says nothing of them (they are not kExogenous).
  std::vector<Obs> expected_observations() const;
  // The observation components no action drives (the loads, the price, the hour), which
  // expected_observations() forecasts.
  static constexpr std::array<int, 5> kExogenous = {2, 3, 4, 5, 6};
  const State& state() const { return state_; }
  int elapsed_steps() const { return steps_; }
  const StepCost& last_cost() const { return last_; }
  // The supply temperature (°C) of set-point index k.
  static double supply_temperature(int k);
  // The chiller's coefficient of performance at a supply temperature (°C): 3.73 at 6 °C,
  // 4.24 at 10 °C, 4.90 at 14 °C (envs/COOLING.md).
  static double chiller_cop(double supply);
  // The equations of envs/COOLING.md for one site; step() is this for each site.
  static SiteStep site_step(int site, double zone, double load_kw, double supply, double valve);
  // How far a zone temperature (°C) is outside the comfort band (K).
  static double comfort_violation(double zone) {
    return (zone > kComfortHigh ? zone - kComfortHigh : 0.0) + (zone < kComfortLow ? kComfortLow - zone : 0.0);
  }
  // The price (€/kWh) and each site's load (kW) at the current step: what the next step
  // will see. The loads do not depend on the actions, so a day's are known in advance.
  double price() const;
  double load(int site) const;

 private:
  State state_{};
  int steps_ = 0;
  StepCost last_;
  std::mt19937_64 rng_{0};
};

// The rule-based controller envs/COOLING.md documents: each valve opens in proportion to
// its zone's temperature (closed at 21.5 °C, fully open at 23.5 °C); the set-point is
// 10 °C, 8 °C while a zone is above 23.5 °C, and 12 °C in the evening price peak while
// every zone is below 22.5 °C.
CoolingPlant::Action cooling_baseline(const std::vector<double>& obs);

}  // namespace tcrl::envs
