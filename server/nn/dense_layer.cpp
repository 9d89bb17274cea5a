#include "nn/dense_layer.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "nn/gemm.h"

namespace tcrl::nn {

DenseLayer::DenseLayer(int n_in, int n_out, Activation activation, Init init, int max_batch,
                       Rng& rng)
    : weight(n_in, n_out),
      bias(1, n_out),
      activation_(activation),
      output_(max_batch, n_out),
      d_pre_(max_batch, n_out),
      d_input_(max_batch, n_in) {
  if (n_in <= 0 || n_out <= 0 || max_batch <= 0) {
    throw std::invalid_argument("dense layer needs positive sizes, got " + std::to_string(n_in) +
                                "x" + std::to_string(n_out) + " batch " +
                                std::to_string(max_batch));
  }
  const double fan_sum = init == Init::he_uniform ? 0.5 * n_in : 0.5 * (n_in + n_out);
  const float limit = static_cast<float>(std::sqrt(3.0 / fan_sum));
  std::uniform_real_distribution<float> uniform(-limit, limit);
  for (Eigen::Index i = 0; i < weight.value.size(); ++i) weight.value.data()[i] = uniform(rng);
}

ConstMatrixMap DenseLayer::forward(const Matrix& x, Eigen::Index rows) {
  if (x.cols() != n_in() || rows > max_batch() || rows > x.rows() || rows < 0) {
    throw std::invalid_argument("dense layer forward: got " + std::to_string(rows) + "x" +
                                std::to_string(x.cols()) + ", expected at most " +
                                std::to_string(max_batch()) + "x" + std::to_string(n_in()));
  }
  input_.matrix = &x;
  n_rows_ = rows;
  input_grad_rows_ = 0;
  auto out = output_.topRows(n_rows_);
  // The bias first, then the product added to it: one pass fewer than adding b afterwards.
  out.rowwise() = bias.value.row(0);
  multiply(top_rows(x, n_rows_), weight.value, out, Into::accumulate);
  switch (activation_) {
    case Activation::identity: break;
    case Activation::relu: out = out.cwiseMax(0.0f); break;
    case Activation::tanh: out.array() = out.array().tanh(); break;
  }
  return top_rows(output_, n_rows_);
}

ConstMatrixMap DenseLayer::backward(const ConstMatrixRef& dy, Gradients want) {
  if (input_.matrix == nullptr || dy.rows() > n_rows_ || dy.cols() != n_out()) {
    throw std::invalid_argument("dense layer backward: got " + std::to_string(dy.rows()) + "x" +
                                std::to_string(dy.cols()) + ", expected at most " +
                                std::to_string(n_rows_) + "x" + std::to_string(n_out()) +
                                (input_.matrix == nullptr ? " after a forward pass" : ""));
  }
  const Eigen::Index rows = dy.rows();
  auto out = output_.topRows(rows);
  auto d_pre = d_pre_.topRows(rows);
  switch (activation_) {
    case Activation::identity: d_pre = dy; break;
    case Activation::relu: d_pre.array() = (out.array() > 0.0f).select(dy.array(), 0.0f); break;
    case Activation::tanh: d_pre.array() = dy.array() * (1.0f - out.array().square()); break;
  }
  if (want != Gradients::input) {
    multiply_transposed_a(top_rows(*input_.matrix, rows), d_pre, weight.grad, Into::overwrite);
    bias.grad = d_pre.colwise().sum();
  }
  input_grad_rows_ = want == Gradients::parameters ? 0 : rows;
  if (input_grad_rows_ > 0) multiply_transposed_b(d_pre, weight.value, d_input_.topRows(rows), Into::overwrite);
  return input_grad();
}

}  // namespace tcrl::nn
