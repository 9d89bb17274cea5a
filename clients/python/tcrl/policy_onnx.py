"""The ONNX form of a tcrl.Policy: the same computation as Policy.act, op for op."""
import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 13


def onnx_model(policy):
    """An onnx.ModelProto computing policy.act on a batch: input ``obs`` float64
    [N, obs_dim], output ``action`` int64 [N] (argmax) or float32 [N, action_dim] (box), or
    for a hybrid policy the outputs ``discrete`` int64 [N] and ``continuous`` float32
    [N, action_dim]."""
    nodes, weights = [], []

    def constant(name, value):
        weights.append(numpy_helper.from_array(np.asarray(value), name))
        return name

    def node(op, inputs, output, **attributes):
        nodes.append(helper.make_node(op, inputs, [output], **attributes))
        return output

    h = "obs"
    if policy.clip is not None:
        h = node("Sub", [h, constant("offset", policy.offset.astype(np.float64))], "centred")
        h = node("Div", [h, constant("scale", policy.scale.astype(np.float64))], "standardised")
        h = node("Clip", [h, constant("clip_low", np.float64(-policy.clip)), constant("clip_high", np.float64(policy.clip))],
                 "clipped")
    def net(layers, h, prefix):
        for i, (weight, bias, activation) in enumerate(layers):
            h = node("MatMul", [h, constant(f"{prefix}weight_{i}", weight.astype(np.float32))], f"{prefix}matmul_{i}")
            h = node("Add", [h, constant(f"{prefix}bias_{i}", bias.astype(np.float32))], f"{prefix}layer_{i}")
            if activation != "identity":
                h = node({"relu": "Relu", "tanh": "Tanh"}[activation], [h], f"{prefix}{activation}_{i}")
        return h

    def box(u, output):
        u = node("Mul", [u, constant("half_range", policy._half)], "scaled_action")
        u = node("Add", [u, constant("center", policy._center)], "box_action")
        u = node("Min", [u, constant("high", policy._high)], "below_high")
        node("Max", [u, constant("low", policy._low)], output)
        return helper.make_tensor_value_info(output, TensorProto.FLOAT, ["N", int(policy._low.size)])

    scaled = node("Cast", [h], "net_input", to=TensorProto.FLOAT)
    h = net(policy.layers, scaled, "")
    if policy.output == "argmax":
        node("ArgMax", [h], "action", axis=1, keepdims=0)
        outputs = [helper.make_tensor_value_info("action", TensorProto.INT64, ["N"])]
    elif policy.output == "box":
        outputs = [box(h, "action")]
    else:  # hybrid: the choice, then the actor given it
        node("ArgMax", [h], "discrete", axis=1, keepdims=0)
        actor_input = scaled
        if policy.condition_on_discrete:
            n = int(policy.action["n"])
            one_hot = node("OneHot", ["discrete", constant("depth", np.int64(n)),
                                      constant("off_on", np.array([0.0, 1.0], dtype=np.float32))], "choice_one_hot",
                           axis=-1)
            actor_input = node("Concat", [scaled, one_hot], "actor_input", axis=1)
        outputs = [helper.make_tensor_value_info("discrete", TensorProto.INT64, ["N"]),
                   box(net(policy.box_layers, actor_input, "actor_"), "continuous")]
    obs = helper.make_tensor_value_info("obs", TensorProto.DOUBLE, ["N", policy.obs_dim])
    graph = helper.make_graph(nodes, f"tcrl_{policy.algo}_greedy_policy", [obs], outputs, initializer=weights)
    model = helper.make_model(graph, producer_name="tcrl", opset_imports=[helper.make_opsetid("", OPSET)])
    model.doc_string = (f"tcrl {policy.algo} greedy policy of session {policy.session} at {policy.env_steps} env steps; "
                        f"input scaling {policy.obs_scaling}")
    return model


__all__ = ["onnx_model", "OPSET", "onnx"]
