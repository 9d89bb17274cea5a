#include "service/policy_export.h"

#include "proto/error.h"
#include "service/wire_views.h"

namespace tcrl::service {
namespace {

using proto::Array;
using proto::Map;
using proto::Value;

Value float32_bin(const float* data, std::size_t n) { return Value(proto::float32_bin(std::span(data, n))); }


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
Map inputs_of(const agents::InputScaler* scaler, int obs_dim) {
  const agents::InputConfig c = scaler ? scaler->config() : agents::InputConfig{};
  // What applies now: auto reads as none or running.
  const agents::ObsScaling mode = scaler ? scaler->mode() : agents::ObsScaling::none;
  std::vector<double> offset(obs_dim, 0.0), scale(obs_dim, 1.0);
  if (mode == agents::ObsScaling::running) {
    offset = scaler->mean();
    scale = scaler->std();
  } else if (mode == agents::ObsScaling::range) {
    for (int i = 0; i < obs_dim; ++i) {
      offset[i] = (c.obs_low[i] + c.obs_high[i]) / 2;
      scale[i] = (c.obs_high[i] - c.obs_low[i]) / 2;
    }
  }
  Map m{{"obs_scaling", agents::obs_scaling_name(mode)},
        {"offset", proto::number_array(offset)},
        {"scale", proto::number_array(scale)}};
  m.emplace_back("clip", mode == agents::ObsScaling::none ? Value() : Value(static_cast<double>(c.obs_clip)));
  return m;
}

// A net's layers; weight is n_in x n_out, stored row-major: row i holds input i's weights.
Array layers_of(const nn::Mlp& net) {
  Array layers;
  for (const nn::DenseLayer& layer : net.layers()) {
    layers.emplace_back(Map{{"n_in", layer.n_in()},
                            {"n_out", layer.n_out()},
                            {"weight", float32_bin(layer.weight.value.data(), layer.weight.value.size())},
                            {"bias", float32_bin(layer.bias.value.data(), layer.bias.value.size())},
                            {"activation", activation_name(layer.activation())}});
  }
  return layers;
}

}  // namespace

Map export_policy(Session& session, bool best) {
  const agents::AgentSpec& spec = session.info().spec;
  std::vector<Array> nets;
  Map inputs;
  agents::ExportKind kind = agents::ExportKind::none;
  const auto read = [&](const agents::Policy& policy) {
    kind = policy.export_kind();
    inputs = inputs_of(policy.input_scaler(), spec.obs_dim);
    for (const nn::Mlp* net : policy.acting_nets()) nets.push_back(layers_of(*net));
  };
  const KeptBest kept = session.kept_best();
  std::int64_t env_steps = session.env_steps();
  if (best) {
    if (!kept.round || !session.read_best_policy(read)) {
      throw proto::ProtocolError(proto::code::kBadField,
                                 "no best policy is kept yet: it is kept from evaluation episodes (a step's "
                                 "evaluation field; the clients' --keep-best)");
    }
    env_steps = kept.round->env_steps;
  } else {
    session.read_policy(read);
    if (kept.acting && kept.round) env_steps = kept.round->env_steps;  // the kept best acts
  }
  // argmax: the index of the largest Q-value, the first on a tie; box: centre + half_range * u,
  // clipped to [low, high]; hybrid: the argmax of layers, then box_layers' box action given it.
  // The policy says which it is: the action space does not.
  if (kind == agents::ExportKind::none) {
    throw proto::ProtocolError(proto::code::kBadField, "a " + spec.algo + " session's policy cannot be exported: it "
                               "acts by no rule of the export format (argmax, box or hybrid)");
  }
  const bool hybrid = kind == agents::ExportKind::hybrid;
  const std::string output = hybrid ? "hybrid" : kind == agents::ExportKind::argmax ? "argmax" : "box";
  Map out{{"format", "tcrl-policy"},
          {"version", 1},
          {"session", session.info().id},
          {"algo", spec.algo},
          {"obs_dim", spec.obs_dim},
          {"env_steps", env_steps},
          {"action", action_space_value(spec.action)},
          {"inputs", std::move(inputs)},
          {"layers", nets.at(0)},
          {"output", output}};
  if (hybrid) {
    // The actor's input is the scaled observation, then the choice one-hot when conditioned.
    const bool conditioned = nets.at(1).front().find("n_in")->number() > spec.obs_dim;
    out.emplace_back("box_layers", nets.at(1));
    out.emplace_back("condition_on_discrete", conditioned);
  }
  if (best || kept.acting) {
    out.emplace_back("evaluation", Map{{"mean_return", kept.round->mean_return}, {"episodes", kept.round->episodes}});
  }
  return out;
}

}  // namespace tcrl::service
