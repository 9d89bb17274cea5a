"""A numpy evaluator for the ONNX operators tcrl's exported policies use (Debian's onnx
1.12 has no runtime): each node is computed by its ONNX definition, in the graph's order."""
import numpy as np
from onnx import TensorProto, numpy_helper

_CAST = {TensorProto.FLOAT: np.float32, TensorProto.DOUBLE: np.float64, TensorProto.INT64: np.int64}


def _attributes(node):
    out = {}
    for a in node.attribute:
        out[a.name] = a.i if a.type == a.INT else a.f if a.type == a.FLOAT else a.s
    return out


def run(model, feeds):
    """The model's outputs for feeds ({input name: array}), as a list in output order."""
    values = {t.name: numpy_helper.to_array(t) for t in model.graph.initializer}
    values.update(feeds)
    for node in model.graph.node:
        x = [values[name] for name in node.input]
        attrs = _attributes(node)
        op = node.op_type
        if op in ("Add", "Sub", "Mul", "Div"):
            y = {"Add": np.add, "Sub": np.subtract, "Mul": np.multiply, "Div": np.divide}[op](x[0], x[1])
        elif op == "MatMul":
            y = np.matmul(x[0], x[1])
        elif op == "Relu":
            y = np.maximum(x[0], x[0].dtype.type(0))
        elif op == "Tanh":
            y = np.tanh(x[0])
        elif op == "Clip":
            y = np.clip(x[0], x[1], x[2])
        elif op == "Cast":
            y = x[0].astype(_CAST[attrs["to"]])
        elif op in ("Min", "Max"):
            y = (np.minimum if op == "Min" else np.maximum)(x[0], x[1])
        elif op == "OneHot":
            depth, off_on = int(x[1]), x[2]
            y = np.where(np.arange(depth) == x[0][..., None], off_on[1], off_on[0]).astype(off_on.dtype)
        elif op == "Concat":
            y = np.concatenate(x, axis=attrs["axis"])
        elif op == "ArgMax":
            y = np.argmax(x[0], axis=attrs.get("axis", 0))
            if attrs.get("keepdims", 1):
                y = np.expand_dims(y, attrs.get("axis", 0))
            y = y.astype(np.int64)
        else:
            raise NotImplementedError(f"operator {op} is not in this evaluator")
        assert y.dtype == x[0].dtype or op in ("Cast", "ArgMax", "OneHot"), f"{op} changed the type to {y.dtype}"
        values[node.output[0]] = y
    return [values[o.name] for o in model.graph.output]
