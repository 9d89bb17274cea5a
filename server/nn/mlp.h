// A multilayer perceptron: a stack of DenseLayers sized for max_batch rows.
#pragma once

#include <vector>

#include "nn/dense_layer.h"

namespace tcrl::nn {

struct MlpSpec {
  int n_in = 0;
  std::vector<int> hidden;                     // widths of the hidden layers
  int n_out = 0;
  Activation hidden_activation = Activation::relu;
  Activation output_activation = Activation::identity;
  // > 0: the output layer's weights start uniform in [-limit, limit] (the DDPG paper's
  // 3e-3 keeps a tanh actor out of saturation); 0: Glorot uniform.
  float output_init_limit = 0.0f;
};

class Mlp {
 public:
  // Hidden layers use He uniform init (ReLU) or Glorot uniform (tanh, identity); the
  // output layer uses Glorot uniform unless spec.output_init_limit is set. Biases start at zero.
  Mlp(const MlpSpec& spec, int max_batch, Rng& rng);

  // Output for the rows of x (a copy of x is kept for backward, so x may change after).
  // Throws std::invalid_argument on a wrong column count or more than max_batch rows.
  ConstMatrixMap forward(const ConstMatrixRef& x);

  // dy is dL/doutput for the first rows of the last forward (fewer than it had when the rest
  // have no gradient). Overwrites the parameter gradients
  // unless `want` is Gradients::input; returns dL/dx unless it is Gradients::parameters
  // (then the view has no rows, and the first layer skips that product).
  ConstMatrixMap backward(const ConstMatrixRef& dy, Gradients want = Gradients::parameters);

  // Every trainable tensor, in a fixed order (weights then bias, layer by layer).
  std::vector<Parameter*> parameters();
  std::vector<const Parameter*> parameters() const;
  // Calls f on every trainable tensor in the order of parameters(), without allocating.
  template <class F>
  void for_each_parameter(F&& f) {
    for (auto& layer : layers_) {
      f(layer.weight);
      f(layer.bias);
    }
  }
  template <class F>
  void for_each_parameter(F&& f) const {
    for (const auto& layer : layers_) {
      f(layer.weight);
      f(layer.bias);
    }
  }

  // Hard copy (target <- online) and Polyak average: this <- tau * other + (1 - tau) * this.
  // Both throw std::invalid_argument when the shapes differ.
  void copy_weights_from(const Mlp& other);
  void polyak_from(const Mlp& other, float tau);

  // Scales all gradients so their global L2 norm is at most max_norm; returns the norm
  // before scaling.
  float clip_grad_norm(float max_norm);

  // False when any weight or bias is inf or NaN.
  bool weights_finite() const;

  const std::vector<DenseLayer>& layers() const { return layers_; }
  int n_in() const { return layers_.front().n_in(); }
  int n_out() const { return layers_.back().n_out(); }
  int max_batch() const { return layers_.front().max_batch(); }

  // What Mlp(spec, max_batch, rng) allocates: weights and biases with their gradients and
  // Adam moments, the kept input and each layer's per-row forward and backward buffers.
  static double memory_bytes(const MlpSpec& spec, int max_batch);
  // Multiply-adds of one row through the layers: a forward pass of n rows costs 2n times
  // this in FLOPs, a backward pass about twice that.
  static double row_multiply_adds(const MlpSpec& spec);
  // The same for this net (a copy of it allocates as much).
  double memory_bytes() const;

 private:
  void check_same_shape(const Mlp& other) const;

  std::vector<DenseLayer> layers_;
  Matrix input_;  // max_batch x n_in: x of the last forward, which the first layer reads
};

}  // namespace tcrl::nn
