// The building-MPC engineer's standard for the cooling plant: a grey-box RC model of each
// site, identified by least squares from days of plant data, then planned with in the same
// forecast MPC as the exact equations (bench/plants/cooling_oracle.h). The model is
//   zone:  T' = T + a_i load_i - b_i o_i max(0, T - T_supply)      (o_i the valve opening)
//   power: P  = sum_i [ c_ik o_i max(0, T_i - T_supply) + p o_i^3 ]  (k the set-point)
// with the comfort band and the tariff known, as they are to the engineer who writes the
// cost. The power is not measured on its own: it is read back from the step's reward,
// which is the cost the engineer wrote. The data come from the plant's incumbent rule with
// small perturbations (the identification experiment), on the days a learner of the same
// seed trains on (envs/COOLING.md, "The identified-model MPC").
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "envs/cooling.h"
#include "envs/incumbent.h"

namespace tcrl::bench {

// One step of plant data, as a learner sees it.
struct CoolingRecord {
  envs::CoolingPlant::Obs obs, next_obs;
  envs::CoolingPlant::Action action;
  double reward = 0;
};

// How the identification days depart from the incumbent: each step, with probability
// setpoint_probability, a set-point drawn uniformly; each valve moved by a uniform draw of
// up to valve_noise (in its [-1, 1] units) and clamped.
struct Perturbation {
  double setpoint_probability = 0.2;
  double valve_noise = 0.3;
};

// What the identification days cost and left, for the report.
struct IdentificationDays {
  std::vector<CoolingRecord> records;
  double mean_return = 0, violation_kh = 0;  // per day
};

// days days of plant data from reset(seed) on, acted by the incumbent as perturbation says.
IdentificationDays identification_days(const envs::Incumbent& incumbent, std::uint64_t seed, int days,
                                       const Perturbation& perturbation);

class IdentifiedCooling {
 public:
  // Fits the model to records by least squares; throws std::invalid_argument when they do
  // not determine it (too few steps, a set-point never used while a valve was open).
  explicit IdentifiedCooling(const std::vector<CoolingRecord>& records);
  // The model's site step, in the plant's terms (envs/cooling.h, CoolingPlant::site_step).
  envs::CoolingPlant::SiteStep site_step(int site, double zone, double load_kw, double supply, double valve) const;
  // Root-mean-square one-step errors on the records it was fitted to: zone (K), power (kW).
  double zone_rmse() const { return zone_rmse_; }
  double power_rmse() const { return power_rmse_; }

 private:
  static constexpr int kSites = envs::CoolingPlant::kSites;
  static constexpr int kSetpoints = envs::CoolingPlant::kSetpoints;
  std::array<double, kSites> load_gain_{}, cooling_gain_{};
  std::array<std::array<double, kSetpoints>, kSites> power_gain_{};
  double pump_ = 0;
  double zone_rmse_ = 0, power_rmse_ = 0;
};

}  // namespace tcrl::bench
