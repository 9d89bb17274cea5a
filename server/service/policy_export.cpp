#include "service/policy_export.h"

#include <cstring>

#include "proto/error.h"

namespace tcrl::service {
namespace {

using proto::Array;
using proto::Map;
using proto::Value;

Array numbers(const std::vector<double>& values) {
  Array out;
  for (double v : values) out.emplace_back(v);
  return out;
}

Value float32_bin(const float* data, std::size_t n) {
  proto::Bin bin;
  bin.bytes.resize(n * sizeof(float));
  if (n > 0) std::memcpy(bin.bytes.data(), data, bin.bytes.size());
  return Value(std::move(bin));
}

const char* activation_name(nn::Activation a) {
  switch (a) {
    case nn::Activation::relu:
      return "relu";
    case nn::Activation::tanh:
      return "tanh";
    case nn::Activation::identity:
      break;
  }
  return "identity";
}

// scaled = clip((x - offset) / scale, -clip, clip), computed in double, then float32.
Map inputs_of(const agents::InputScaler& scaler, int obs_dim) {
  const agents::InputConfig& c = scaler.config();
  std::vector<double> offset(obs_dim, 0.0), scale(obs_dim, 1.0);
  const char* kind = "none";
  if (c.obs_scaling == agents::ObsScaling::running) {
    kind = "running";
    offset = scaler.mean();
    scale = scaler.std();
  } else if (c.obs_scaling == agents::ObsScaling::range) {
    kind = "range";
    for (int i = 0; i < obs_dim; ++i) {
      offset[i] = (c.obs_low[i] + c.obs_high[i]) / 2;
      scale[i] = (c.obs_high[i] - c.obs_low[i]) / 2;
    }
  }
  Map m{{"obs_scaling", kind}, {"offset", numbers(offset)}, {"scale", numbers(scale)}};
  m.emplace_back("clip", c.obs_scaling == agents::ObsScaling::none ? Value() : Value(static_cast<double>(c.obs_clip)));
  return m;
}

}  // namespace

Map export_policy(Session& session) {
  const agents::AgentSpec& spec = session.info().spec;
  if (spec.action.has_discrete() && !spec.action.low.empty()) {
    throw proto::ProtocolError(proto::code::kUnavailable,
                               "export of hybrid sessions (" + spec.algo + ") is not supported yet: only discrete and "
                               "box sessions can be exported");
  }
  Array layers;
  session.read_acting_net([&](const nn::Mlp& net) {
    for (const nn::DenseLayer& layer : net.layers()) {
      // weight is n_in x n_out, stored row-major: row i holds input i's weights.
      layers.emplace_back(Map{{"n_in", layer.n_in()},
                              {"n_out", layer.n_out()},
                              {"weight", float32_bin(layer.weight.value.data(), layer.weight.value.size())},
                              {"bias", float32_bin(layer.bias.value.data(), layer.bias.value.size())},
                              {"activation", activation_name(layer.activation())}});
    }
  });
  Map action;
  std::string output;
  if (spec.action.has_discrete()) {
    action = {{"n", spec.action.n}};
    output = "argmax";  // the greedy action: the index of the largest Q-value, the first on a tie
  } else {
    action = {{"low", numbers({spec.action.low.begin(), spec.action.low.end()})},
              {"high", numbers({spec.action.high.begin(), spec.action.high.end()})}};
    output = "box";  // centre + half_range * u, clipped to [low, high]
  }
  return {{"format", "tcrl-policy"},
          {"version", 1},
          {"session", session.info().id},
          {"algo", spec.algo},
          {"obs_dim", spec.obs_dim},
          {"env_steps", session.env_steps()},
          {"action", std::move(action)},
          {"inputs", inputs_of(session.input_scaler(), spec.obs_dim)},
          {"layers", std::move(layers)},
          {"output", output}};
}

}  // namespace tcrl::service
