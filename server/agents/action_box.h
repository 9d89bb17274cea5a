// Maps a tanh output in [-1, 1] to a box action space and clips to its bounds.
#pragma once

#include "agents/action.h"
#include "nn/matrix.h"

namespace tcrl::agents {

struct ActionBox {
  explicit ActionBox(const ActionSpace& space);

  // u (rows of [-1, 1] values) -> center + half_range * u, in place.
  void to_action_units(nn::MatrixRef u) const;
  // Clips every row to [low, high], in place.
  void clip(nn::MatrixRef a) const;

  Eigen::RowVectorXf low;
  Eigen::RowVectorXf high;
  Eigen::RowVectorXf center;      // (high + low) / 2
  Eigen::RowVectorXf half_range;  // (high - low) / 2
};

}  // namespace tcrl::agents
