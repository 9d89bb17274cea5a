// A value per point of a grid over two temperatures (°C), read between the points by
// bilinear interpolation and clamped at the edges: the oracles' tables of the best cost
// from a step to the day's end (bench/plants/*_oracle.h); and the day's run on the plant.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace tcrl::bench {

struct Axis {
  double low = 0, high = 1, step = 0.1;
  int size() const { return static_cast<int>(std::lround((high - low) / step)) + 1; }
  double at(int i) const { return low + step * i; }
};

// A position on an axis: the lower point and the weight of the upper one.
struct Cell {
  int index;
  double weight;
};

class ValueTable {
 public:
  ValueTable(const Axis& x, const Axis& y)
      : x_(x), y_(y), nx_(x.size()), ny_(y.size()), values_(static_cast<std::size_t>(nx_) * ny_, 0.0) {
    if (nx_ < 2 || ny_ < 2) throw std::invalid_argument("a value table needs 2 or more points per axis");
  }
  const Axis& x() const { return x_; }
  const Axis& y() const { return y_; }
  Cell x_cell(double v) const { return cell(x_, nx_, v); }
  Cell y_cell(double v) const { return cell(y_, ny_, v); }
  double at(const Cell& a, const Cell& b) const {
    const double* row0 = &values_[static_cast<std::size_t>(a.index) * ny_];
    const double* row1 = row0 + ny_;
    const double v0 = row0[b.index] + b.weight * (row0[b.index + 1] - row0[b.index]);
    const double v1 = row1[b.index] + b.weight * (row1[b.index + 1] - row1[b.index]);
    return v0 + a.weight * (v1 - v0);
  }
  double at(double x, double y) const { return at(x_cell(x), y_cell(y)); }
  double& operator()(int i, int j) { return values_[static_cast<std::size_t>(i) * ny_ + j]; }

 private:
  static Cell cell(const Axis& axis, int n, double v) {
    const double pos = std::clamp((v - axis.low) / axis.step, 0.0, static_cast<double>(n - 1));
    const int i = std::min(static_cast<int>(pos), n - 2);
    return {i, pos - i};
  }

  Axis x_, y_;
  int nx_, ny_;
  std::vector<double> values_;
};

// Runs a day on plant from where it stands, each step's action chosen by choose(step, the
// plant's state), and returns the day's totals: how the oracles run their policies.
template <class Plant, class Choose>
typename Plant::StepCost run_day(Plant& plant, int steps, Choose choose) {
  typename Plant::StepCost totals;
  for (int t = 0; t < steps; ++t) {
    plant.step(choose(t, plant.state()));
    totals.energy_kwh += plant.last_cost().energy_kwh;
    totals.cost += plant.last_cost().cost;
    totals.violation_kh += plant.last_cost().violation_kh;
  }
  return totals;
}

// Runs a day as run_day does, replanning as the forecast MPCs do: plan(state) first at
// every replan_every-th step (checked: 1 or more, and steps within a day of day_steps),
// then choose(steps since that plan, the plant's state).
template <class Plant, class Plan, class Choose>
typename Plant::StepCost run_day_replanning(Plant& plant, int steps, int day_steps, int replan_every, Plan plan,
                                            Choose choose) {
  if (replan_every < 1) throw std::invalid_argument("the forecast MPC replans every 1 or more steps");
  if (steps < 0 || steps > day_steps) {
    throw std::invalid_argument("the forecast MPC runs 0 to " + std::to_string(day_steps) + " steps of a day");
  }
  int planned_at = 0;
  return run_day(plant, steps, [&](int t, const typename Plant::State& s) {
    if (t % replan_every == 0) {
      plan(s);
      planned_at = t;
    }
    return choose(t - planned_at, s);
  });
}

}  // namespace tcrl::bench
