// A fully connected layer fused with its activation: y = act(x W + b).
// Buffers for up to max_batch rows are allocated once at construction.
#pragma once

#include "nn/matrix.h"
#include "nn/parameter.h"
#include "nn/rng.h"

namespace tcrl::nn {

enum class Activation { identity, relu, tanh };
enum class Init { he_uniform, glorot_uniform };

class DenseLayer {
 public:
  DenseLayer(int n_in, int n_out, Activation activation, Init init, int max_batch, Rng& rng);

  // Computes y for the rows of x (at most max_batch) and keeps x and y for backward.
  // Throws std::invalid_argument on a wrong column count or too many rows.
  ConstMatrixMap forward(const ConstMatrixRef& x);

  // dy is dL/dy for the rows of the last forward. Overwrites weight.grad and
  // bias.grad when param_grads is true; returns dL/dx.
  ConstMatrixMap backward(const ConstMatrixRef& dy, bool param_grads = true);

  // y and dL/dx of the last forward and backward passes.
  ConstMatrixMap output() const { return top_rows(output_, n_rows_); }
  ConstMatrixMap input_grad() const { return top_rows(d_input_, n_rows_); }

  int n_in() const { return static_cast<int>(weight.value.rows()); }
  int n_out() const { return static_cast<int>(weight.value.cols()); }
  int max_batch() const { return static_cast<int>(input_.rows()); }
  Activation activation() const { return activation_; }

  Parameter weight;  // n_in x n_out
  Parameter bias;    // 1 x n_out

 private:
  Activation activation_;
  Matrix input_;    // max_batch x n_in: x of the last forward
  Matrix output_;   // max_batch x n_out: y of the last forward
  Matrix d_pre_;    // max_batch x n_out: dL/d(xW + b)
  Matrix d_input_;  // max_batch x n_in: dL/dx
  Eigen::Index n_rows_ = 0;
};

}  // namespace tcrl::nn
