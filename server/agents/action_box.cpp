#include "agents/action_box.h"

namespace tcrl::agents {

ActionBox::ActionBox(const ActionSpace& space)
    : low(Eigen::Map<const Eigen::RowVectorXf>(space.low.data(), space.continuous_dim())),
      high(Eigen::Map<const Eigen::RowVectorXf>(space.high.data(), space.continuous_dim())),
      center(0.5f * (high + low)),
      half_range(0.5f * (high - low)) {}

void ActionBox::to_action_units(nn::MatrixRef u) const {
  u.array().rowwise() *= half_range.array();
  u.rowwise() += center;
}

void ActionBox::clip(nn::MatrixRef a) const {
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    a.row(i) = a.row(i).cwiseMax(low).cwiseMin(high);
  }
}

}  // namespace tcrl::agents
