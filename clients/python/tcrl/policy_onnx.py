"""The ONNX form of a tcrl.Policy: the same computation as Policy.act, op for op."""
import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 13


def onnx_model(policy):
    """An onnx.ModelProto computing policy.act on a batch: input ``obs`` float64
    [N, obs_dim], output ``action`` int64 [N] (argmax) or float32 [N, action_dim] (box)."""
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
    h = node("Cast", [h], "net_input", to=TensorProto.FLOAT)
    for i, (weight, bias, activation) in enumerate(policy.layers):
        h = node("MatMul", [h, constant(f"weight_{i}", weight.astype(np.float32))], f"matmul_{i}")
        h = node("Add", [h, constant(f"bias_{i}", bias.astype(np.float32))], f"layer_{i}")
        if activation != "identity":
            h = node({"relu": "Relu", "tanh": "Tanh"}[activation], [h], f"{activation}_{i}")
    if policy.output == "argmax":
        node("ArgMax", [h], "action", axis=1, keepdims=0)
        action = helper.make_tensor_value_info("action", TensorProto.INT64, ["N"])
    else:
        h = node("Mul", [h, constant("half_range", policy._half)], "scaled_action")
        h = node("Add", [h, constant("center", policy._center)], "box_action")
        h = node("Min", [h, constant("high", policy._high)], "below_high")
        node("Max", [h, constant("low", policy._low)], "action")
        action = helper.make_tensor_value_info("action", TensorProto.FLOAT, ["N", int(policy._low.size)])
    obs = helper.make_tensor_value_info("obs", TensorProto.DOUBLE, ["N", policy.obs_dim])
    graph = helper.make_graph(nodes, f"tcrl_{policy.algo}_greedy_policy", [obs], [action], initializer=weights)
    model = helper.make_model(graph, producer_name="tcrl", opset_imports=[helper.make_opsetid("", OPSET)])
    model.doc_string = (f"tcrl {policy.algo} greedy policy of session {policy.session} at {policy.env_steps} env steps; "
                        f"input scaling {policy.obs_scaling}")
    return model


__all__ = ["onnx_model", "OPSET", "onnx"]
