// A fully connected layer fused with its activation: y = act(x W + b).
// Buffers for up to max_batch rows are allocated once at construction.
#pragma once

#include "nn/matrix.h"
#include "nn/parameter.h"
#include "nn/rng.h"

namespace tcrl::nn {

enum class Activation { identity, relu, tanh };
enum class Init { he_uniform, glorot_uniform };

// What a backward pass computes: the parameter gradients, dL/dx, or both.
enum class Gradients { parameters, input, both };

class DenseLayer {
 public:
  DenseLayer(int n_in, int n_out, Activation activation, Init init, int max_batch, Rng& rng);

  // Computes y for the first `rows` rows of x (at most max_batch). The layer keeps a view of
  // x, not a copy, for backward: x must stay unchanged until then. Throws
  // std::invalid_argument on a wrong column count or too many rows.
  ConstMatrixMap forward(const Matrix& x, Eigen::Index rows);
  ConstMatrixMap forward(const Matrix& x) { return forward(x, x.rows()); }
  ConstMatrixMap forward(Matrix&&) = delete;  // a temporary would be gone before backward
  ConstMatrixMap forward(Matrix&&, Eigen::Index) = delete;

  // dy is dL/dy for the first rows of the last forward (all of them, or fewer when the rest
  // have no gradient: those rows then cost nothing). Overwrites weight.grad and bias.grad
  // unless `want` is Gradients::input; computes and returns dL/dx unless it is
  // Gradients::parameters (then the returned view has no rows).
  ConstMatrixMap backward(const ConstMatrixRef& dy, Gradients want = Gradients::both);

  // The whole output buffer: the last forward's y is its first rows (the next layer's input).
  const Matrix& output_buffer() const { return output_; }
  // y and dL/dx of the last forward and backward passes (dL/dx has no rows if not computed).
  ConstMatrixMap output() const { return top_rows(output_, n_rows_); }
  ConstMatrixMap input_grad() const { return top_rows(d_input_, input_grad_rows_); }

  int n_in() const { return static_cast<int>(weight.value.rows()); }
  int n_out() const { return static_cast<int>(weight.value.cols()); }
  int max_batch() const { return static_cast<int>(output_.rows()); }
  Activation activation() const { return activation_; }

  Parameter weight;  // n_in x n_out
  Parameter bias;    // 1 x n_out

 private:
  // x of the last forward (its first n_rows_ rows). A copied or moved layer does not take
  // it over, since it points into another object's buffer: the copy's backward then asks for
  // a forward of its own instead of reading memory that may be gone.
  struct InputView {
    const Matrix* matrix = nullptr;
    InputView() = default;
    InputView(const InputView&) {}
    InputView& operator=(const InputView&) {
      matrix = nullptr;
      return *this;
    }
  };

  Activation activation_;
  InputView input_;
  Matrix output_;   // max_batch x n_out: y of the last forward
  Matrix d_pre_;    // max_batch x n_out: dL/d(xW + b)
  Matrix d_input_;  // max_batch x n_in: dL/dx
  Eigen::Index n_rows_ = 0;
  Eigen::Index input_grad_rows_ = 0;
};

}  // namespace tcrl::nn
