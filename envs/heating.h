// A heat-pump-heated office zone, a second building benchmark (envs/HEATING.md): an air-to-
// water heat pump with a compressor level (stages 0-3, or modulating) whose efficiency falls
// with the level and with the outdoor temperature, and a split of its heat between the
// floor slab (slow, stores heat) and a fan coil (fast, costs fan power). Weather, gains and
// prices are seeded per day; signals are in raw units (°C, W, Wh, c/kWh). Double precision,
// with an exact-state setter like the other envs.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "envs/step_result.h"

namespace tcrl::envs {

class HeatingPlant {
 public:
  static constexpr int kStages = 4;            // 0 (off) to 3
  static constexpr double kMaxLevel = 3.0;
  static constexpr int kObsDim = 9;            // zone, slab, outdoor (°C), electric W, energy today Wh, price c/kWh, sin, cos of the hour, occupied
  static constexpr int kStepsPerDay = 96;      // 15-minute steps
  static constexpr int kMaxEpisodeSteps = kStepsPerDay;
  static constexpr int kStateDim = 6;          // zone, slab (°C), step of the day, day mean outdoor (°C), outdoor noise (K), solar peak (W)
  static constexpr double kStepHours = 0.25;
  static constexpr double kComfortPrice = 80.0;  // c per K·h outside the comfort band
  // What a forecast can know of the weather: the outdoor deviation decays by this factor a
  // step (AR(1)); a day's solar peak is drawn from 0 to 2 kW, so its mean is 1 kW; the sun
  // shines from 8:00 to 16:00.
  static constexpr double kOutdoorNoiseDecay = 0.95;
  static constexpr double kMaxSolarPeak = 2000.0, kSunrise = 8.0, kSunset = 16.0;
  using Obs = std::array<double, kObsDim>;
  using State = std::array<double, kStateDim>;

  struct Action {
    double level = 0.0;  // compressor level in [0, 3]: a stage, or a modulating fraction of it
    double split = 0.0;  // in [-1, 1]: (split + 1) / 2 of the heat goes to the slab, the rest to the fan coil
  };
  // What one step cost: electricity in kWh and its cost in c, comfort violation in K·h.
  struct StepCost {
    double energy_kwh = 0, cost = 0, violation_kh = 0;
  };
  // What the weather, the people and the tariff do at a step: they do not depend on the
  // actions, so a day's are known in advance (the oracle's view).
  struct Inputs {
    double outdoor = 0, solar_w = 0, internal_w = 0, price = 0;
    bool occupied = false;
  };
  // One step from zone and slab temperatures under given inputs.
  struct Transition {
    double zone = 0, slab = 0, electric_w = 0, violation_k = 0;
  };

  Obs reset(std::optional<std::uint64_t> seed = std::nullopt);
  void set_state(const State& state);
  StepResult<kObsDim> step(const Action& action);
  Obs observation() const;
  // What a day-ahead forecast says the observations from the current step to the day's end
  // will be, the current one first: the outdoor temperature from the day's mean and swing
  // with the deviation seen now decaying as the weather's does, the tariff, the hour and
  // the occupancy. Its other components (zone, slab, power, energy) are the current ones
  // throughout: a forecast says nothing of them (they are not kExogenous).
  std::vector<Obs> expected_observations() const;
  // The observation components no action drives (outdoor, price, the hour, occupied),
  // which expected_observations() forecasts.
  static constexpr std::array<int, 5> kExogenous = {2, 5, 6, 7, 8};
  const State& state() const { return state_; }
  int elapsed_steps() const { return steps_; }
  const StepCost& last_cost() const { return last_; }
  Inputs inputs() const;  // at the current step

  // The equations of envs/HEATING.md; step() is this.
  static Transition advance(double zone, double slab, const Inputs& in, const Action& action);
  // The heat pump's coefficient of performance at a level (0-3) and outdoor temperature.
  static double cop(double level, double outdoor);
  // The comfort band at an hour: occupied 7:00-19:00 (°C).
  static std::array<double, 2> comfort_band(bool occupied);

 private:
  State state_{};
  int steps_ = 0;
  double energy_today_wh_ = 0, last_electric_w_ = 0;
  StepCost last_;
  std::mt19937_64 rng_{0};
};

// The thermostat envs/HEATING.md documents as the simple baseline: 21 °C while occupied,
// 17 °C otherwise, one stage per kelvin below the set-point, half the heat to the slab.
HeatingPlant::Action heating_baseline(const std::vector<double>& obs);

}  // namespace tcrl::envs
