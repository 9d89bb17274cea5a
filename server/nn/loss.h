// Regression losses over a vector of errors e = prediction - target.
#pragma once

#include "nn/matrix.h"

namespace tcrl::nn {

enum class LossKind {
  mse,    // mean of e^2
  huber,  // mean of 0.5 e^2 for |e| <= delta, delta (|e| - 0.5 delta) beyond
};

// Returns the mean loss over the errors and writes dLoss/de (already divided by
// the count) into grad, which must have the same size as error.
float regression_loss(LossKind kind, float huber_delta, const Eigen::Ref<const Vector>& error,
                      Eigen::Ref<Vector> grad);

}  // namespace tcrl::nn
