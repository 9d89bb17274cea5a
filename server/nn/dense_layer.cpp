#include "nn/dense_layer.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::nn {

DenseLayer::DenseLayer(int n_in, int n_out, Activation activation, Init init, int max_batch,
                       Rng& rng)
    : weight(n_in, n_out),
      bias(1, n_out),
      activation_(activation),
      input_(max_batch, n_in),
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

ConstMatrixMap DenseLayer::forward(const ConstMatrixRef& x) {
  if (x.cols() != n_in() || x.rows() > max_batch()) {
    throw std::invalid_argument("dense layer forward: got " + std::to_string(x.rows()) + "x" +
                                std::to_string(x.cols()) + ", expected at most " +
                                std::to_string(max_batch()) + "x" + std::to_string(n_in()));
  }
  n_rows_ = x.rows();
  auto in = input_.topRows(n_rows_);
  auto out = output_.topRows(n_rows_);
  in = x;
  out.noalias() = in * weight.value;
  out.rowwise() += bias.value.row(0);
  switch (activation_) {
    case Activation::identity: break;
    case Activation::relu: out = out.cwiseMax(0.0f); break;
    case Activation::tanh: out.array() = out.array().tanh(); break;
  }
  return top_rows(output_, n_rows_);
}

ConstMatrixMap DenseLayer::backward(const ConstMatrixRef& dy, bool param_grads) {
  if (dy.rows() != n_rows_ || dy.cols() != n_out()) {
    throw std::invalid_argument("dense layer backward: got " + std::to_string(dy.rows()) + "x" +
                                std::to_string(dy.cols()) + ", expected " +
                                std::to_string(n_rows_) + "x" + std::to_string(n_out()));
  }
  auto out = output_.topRows(n_rows_);
  auto d_pre = d_pre_.topRows(n_rows_);
  switch (activation_) {
    case Activation::identity: d_pre = dy; break;
    case Activation::relu: d_pre.array() = (out.array() > 0.0f).select(dy.array(), 0.0f); break;
    case Activation::tanh: d_pre.array() = dy.array() * (1.0f - out.array().square()); break;
  }
  if (param_grads) {
    weight.grad.noalias() = input_.topRows(n_rows_).transpose() * d_pre;
    bias.grad = d_pre.colwise().sum();
  }
  d_input_.topRows(n_rows_).noalias() = d_pre * weight.value.transpose();
  return top_rows(d_input_, n_rows_);
}

}  // namespace tcrl::nn
