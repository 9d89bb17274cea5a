#include "bench/plants/cooling_identification.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

namespace tcrl::bench {
namespace {

using envs::CoolingPlant;

double opening_of(double valve) { return (std::clamp(valve, -1.0, 1.0) + 1.0) / 2.0; }

// What the valve can take away at most: o max(0, T - T_supply) (K), the RC model's driving term.
double driving(double opening, double zone, double supply) { return opening * std::max(0.0, zone - supply); }

int setpoint_of(double supply) {
  int best = 0;
  for (int k = 1; k < CoolingPlant::kSetpoints; ++k) {
    if (std::abs(CoolingPlant::supply_temperature(k) - supply) <
        std::abs(CoolingPlant::supply_temperature(best) - supply)) {
      best = k;
    }
  }
  return best;
}

// The step's electric power (kW), read back from its reward: reward = -(P dt price + comfort price
// x the next zones' violation x dt).
double power_of(const CoolingRecord& r) {
  double violation = 0;
  for (int i = 0; i < CoolingPlant::kSites; ++i) violation += CoolingPlant::comfort_violation(r.next_obs[i]);
  const double price = r.obs[4];
  return (-r.reward - CoolingPlant::kComfortPrice * violation * CoolingPlant::kStepHours) /
         (price * CoolingPlant::kStepHours);
}

// Least squares with a check that the data determine every coefficient.
Eigen::VectorXd solve(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const std::string& what) {
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < a.cols()) {
    throw std::invalid_argument("the identification data do not determine the " + what + " (rank " +
                                std::to_string(qr.rank()) + " of " + std::to_string(a.cols()) +
                                "): perturb more, or for more days");
  }
  return qr.solve(b);
}

double rmse(const Eigen::MatrixXd& a, const Eigen::VectorXd& x, const Eigen::VectorXd& b) {
  return std::sqrt((a * x - b).squaredNorm() / static_cast<double>(b.size()));
}

}  // namespace

IdentificationDays identification_days(const envs::Incumbent& incumbent, std::uint64_t seed, int days,
                                       const Perturbation& perturbation) {
  CoolingPlant plant;
  std::mt19937_64 rng(seed ^ 0x1de47ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0), valve_noise(-perturbation.valve_noise, perturbation.valve_noise);
  std::uniform_int_distribution<int> any_setpoint(0, CoolingPlant::kSetpoints - 1);
  IdentificationDays out;
  for (int d = 0; d < days; ++d) {
    CoolingPlant::Obs obs = d == 0 ? plant.reset(seed) : plant.reset();
    for (int t = 0; t < CoolingPlant::kStepsPerDay; ++t) {
      const envs::EnvAction proposed = incumbent(std::vector<double>(obs.begin(), obs.end()));
      CoolingPlant::Action action;
      action.setpoint = unit(rng) < perturbation.setpoint_probability ? any_setpoint(rng) : proposed.discrete;
      for (int i = 0; i < CoolingPlant::kSites; ++i) {
        action.valve[i] = std::clamp(proposed.continuous.at(i) + valve_noise(rng), -1.0, 1.0);
      }
      const auto step = plant.step(action);
      out.records.push_back({obs, step.obs, action, step.reward});
      out.mean_return += step.reward / days;
      out.violation_kh += plant.last_cost().violation_kh / days;
      obs = step.obs;
    }
  }
  return out;
}

IdentifiedCooling::IdentifiedCooling(const std::vector<CoolingRecord>& records) {
  const auto n = static_cast<Eigen::Index>(records.size());
  if (n < 20) throw std::invalid_argument("the identification needs 20 or more steps, got " + std::to_string(n));
  double zone_sq = 0;
  for (int i = 0; i < kSites; ++i) {
    Eigen::MatrixXd a(n, 2);
    Eigen::VectorXd b(n);
    for (Eigen::Index r = 0; r < n; ++r) {
      const CoolingRecord& rec = records[r];
      const double supply = CoolingPlant::supply_temperature(rec.action.setpoint);
      a(r, 0) = rec.obs[2 + i];
      a(r, 1) = -driving(opening_of(rec.action.valve[i]), rec.obs[i], supply);
      b(r) = rec.next_obs[i] - rec.obs[i];
    }
    const Eigen::VectorXd x = solve(a, b, "zone " + std::to_string(i + 1) + "'s model");
    load_gain_[i] = x(0);
    cooling_gain_[i] = x(1);
    zone_sq += std::pow(rmse(a, x, b), 2) / kSites;
  }
  zone_rmse_ = std::sqrt(zone_sq);

  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, kSites * kSetpoints + 1);
  Eigen::VectorXd b(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const CoolingRecord& rec = records[r];
    const int k = rec.action.setpoint;
    const double supply = CoolingPlant::supply_temperature(k);
    for (int i = 0; i < kSites; ++i) {
      const double o = opening_of(rec.action.valve[i]);
      a(r, i * kSetpoints + k) = driving(o, rec.obs[i], supply);
      a(r, kSites * kSetpoints) += o * o * o;
    }
    b(r) = power_of(rec);
  }
  const Eigen::VectorXd x = solve(a, b, "power model (each set-point needs steps with an open valve)");
  for (int i = 0; i < kSites; ++i) {
    for (int k = 0; k < kSetpoints; ++k) power_gain_[i][k] = x(i * kSetpoints + k);
  }
  pump_ = x(kSites * kSetpoints);
  power_rmse_ = rmse(a, x, b);
}

CoolingPlant::SiteStep IdentifiedCooling::site_step(int site, double zone, double load_kw, double supply,
                                                    double valve) const {
  const double o = opening_of(valve);
  const double drive = driving(o, zone, supply);
  CoolingPlant::SiteStep out;
  out.next_zone = zone + load_gain_[site] * load_kw - cooling_gain_[site] * drive;
  out.electric_kw = power_gain_[site][setpoint_of(supply)] * drive + pump_ * o * o * o;
  out.violation_k = CoolingPlant::comfort_violation(out.next_zone);
  return out;
}

}  // namespace tcrl::bench
