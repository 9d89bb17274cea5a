#include "nn/mlp.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tcrl::nn {

Mlp::Mlp(const MlpSpec& spec, int max_batch, Rng& rng)
    : input_(std::max(max_batch, 0), std::max(spec.n_in, 0)) {  // DenseLayer refuses bad sizes
  int n_in = spec.n_in;
  layers_.reserve(spec.hidden.size() + 1);
  const Init hidden_init =
      spec.hidden_activation == Activation::relu ? Init::he_uniform : Init::glorot_uniform;
  for (int width : spec.hidden) {
    layers_.emplace_back(n_in, width, spec.hidden_activation, hidden_init, max_batch, rng);
    n_in = width;
  }
  layers_.emplace_back(n_in, spec.n_out, spec.output_activation, Init::glorot_uniform, max_batch,
                       rng);
  if (spec.output_init_limit > 0.0f) {
    std::uniform_real_distribution<float> uniform(-spec.output_init_limit, spec.output_init_limit);
    Matrix& w = layers_.back().weight.value;
    for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = uniform(rng);
  }
}

namespace {

// One layer's weights and biases (value, gradient, two Adam moments), and its output, d_pre
// and d_input per row.
double layer_bytes(int n_in, int n_out, int max_batch) {
  const double params = double(n_in) * n_out + n_out;
  return sizeof(float) * (4 * params + double(max_batch) * (n_in + 2.0 * n_out));
}

}  // namespace

double Mlp::row_multiply_adds(const MlpSpec& spec) {
  double macs = 0;
  int n_in = spec.n_in;
  for (const int width : spec.hidden) {
    macs += double(n_in) * width;
    n_in = width;
  }
  return macs + double(n_in) * spec.n_out;
}

double Mlp::memory_bytes(const MlpSpec& spec, int max_batch) {
  double bytes = sizeof(float) * double(max_batch) * spec.n_in;  // the kept input
  int n_in = spec.n_in;
  std::vector<int> widths = spec.hidden;
  widths.push_back(spec.n_out);
  for (int n_out : widths) {
    bytes += layer_bytes(n_in, n_out, max_batch);
    n_in = n_out;
  }
  return bytes;
}

double Mlp::memory_bytes() const {
  double bytes = sizeof(float) * double(max_batch()) * n_in();
  for (const DenseLayer& layer : layers_) bytes += layer_bytes(layer.n_in(), layer.n_out(), layer.max_batch());
  return bytes;
}

ConstMatrixMap Mlp::forward(const ConstMatrixRef& x) {
  if (x.cols() != n_in() || x.rows() > max_batch()) {
    throw std::invalid_argument("network forward: got " + std::to_string(x.rows()) + "x" +
                                std::to_string(x.cols()) + ", expected at most " +
                                std::to_string(max_batch()) + "x" + std::to_string(n_in()));
  }
  const Eigen::Index rows = x.rows();
  input_.topRows(rows) = x;
  layers_.front().forward(input_, rows);
  // Each layer reads the one below's output buffer in place.
  for (std::size_t i = 1; i < layers_.size(); ++i) layers_[i].forward(layers_[i - 1].output_buffer(), rows);
  return layers_.back().output();
}

ConstMatrixMap Mlp::backward(const ConstMatrixRef& dy, Gradients want) {
  // Every layer above the first passes dL/dx down; only the first may skip it.
  const auto wanted = [&](std::size_t i) { return i > 0 && want == Gradients::parameters ? Gradients::both : want; };
  const std::size_t last = layers_.size() - 1;
  layers_[last].backward(dy, wanted(last));
  for (std::size_t i = last; i-- > 0;) layers_[i].backward(layers_[i + 1].input_grad(), wanted(i));
  return layers_.front().input_grad();
}

std::vector<Parameter*> Mlp::parameters() {
  std::vector<Parameter*> params;
  for (auto& layer : layers_) {
    params.push_back(&layer.weight);
    params.push_back(&layer.bias);
  }
  return params;
}

std::vector<const Parameter*> Mlp::parameters() const {
  std::vector<const Parameter*> params;
  for (const auto& layer : layers_) {
    params.push_back(&layer.weight);
    params.push_back(&layer.bias);
  }
  return params;
}

void Mlp::check_same_shape(const Mlp& other) const {
  bool same = layers_.size() == other.layers_.size();
  for (std::size_t i = 0; same && i < layers_.size(); ++i) {
    same = layers_[i].n_in() == other.layers_[i].n_in() &&
           layers_[i].n_out() == other.layers_[i].n_out();
  }
  if (!same) throw std::invalid_argument("networks differ in shape");
}

void Mlp::copy_weights_from(const Mlp& other) {
  check_same_shape(other);
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    layers_[i].weight.value = other.layers_[i].weight.value;
    layers_[i].bias.value = other.layers_[i].bias.value;
  }
}

void Mlp::polyak_from(const Mlp& other, float tau) {
  check_same_shape(other);
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    auto& w = layers_[i].weight.value;
    auto& b = layers_[i].bias.value;
    w = tau * other.layers_[i].weight.value + (1.0f - tau) * w;
    b = tau * other.layers_[i].bias.value + (1.0f - tau) * b;
  }
}

float Mlp::clip_grad_norm(float max_norm) {
  double sum_sq = 0.0;
  for_each_parameter([&](const Parameter& p) { sum_sq += p.grad.squaredNorm(); });
  const float norm = static_cast<float>(std::sqrt(sum_sq));
  if (norm > max_norm && norm > 0.0f) {
    const float scale = max_norm / norm;
    for_each_parameter([&](Parameter& p) { p.grad *= scale; });
  }
  return norm;
}

bool Mlp::weights_finite() const {
  bool finite = true;
  for_each_parameter([&](const Parameter& p) { finite = finite && p.value.allFinite(); });
  return finite;
}

}  // namespace tcrl::nn
