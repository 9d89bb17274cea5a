// A trainable tensor with its gradient and its own Adam moments.
#pragma once

#include "nn/matrix.h"

namespace tcrl::nn {

struct Parameter {
  Matrix value;   // the weights
  Matrix grad;    // dL/dvalue from the last backward pass
  Matrix adam_m;  // Adam first moment
  Matrix adam_v;  // Adam second moment

  Parameter(Eigen::Index rows, Eigen::Index cols)
      : value(Matrix::Zero(rows, cols)),
        grad(Matrix::Zero(rows, cols)),
        adam_m(Matrix::Zero(rows, cols)),
        adam_v(Matrix::Zero(rows, cols)) {}
};

}  // namespace tcrl::nn
