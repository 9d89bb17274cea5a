"""Runs an exported ONNX model through onnxruntime-node, a real ONNX runtime that npm
ships with its CPU binaries (scripts/setup.sh installs it into TCRL_NODE_DIR, by default
~/.cache/tcrl/node). Debian's onnx has no runtime of its own."""
import json
import os
import shutil
import subprocess

import numpy as np

RUNNER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "onnx_node_runner.js")
NODE_DIR = os.environ.get("TCRL_NODE_DIR", os.path.join(os.path.expanduser("~"), ".cache", "tcrl", "node"))
_TYPES = {np.dtype(np.float32): "float32", np.dtype(np.float64): "float64", np.dtype(np.int64): "int64"}
_DTYPES = {"float32": np.float32, "float64": np.float64, "int64": np.int64}


def missing():
    """Why the runtime cannot be used here, or None when it can."""
    if shutil.which("node") is None:
        return "node is not installed"
    if not os.path.isdir(os.path.join(NODE_DIR, "node_modules", "onnxruntime-node")):
        return f"onnxruntime-node is not in {NODE_DIR} (scripts/setup.sh installs it from npm)"
    return None


def run(model_path, feeds):
    """The model's outputs for feeds ({input name: array}), as a list in output order."""
    inputs = {name: {"type": _TYPES[a.dtype], "dims": list(a.shape), "data": a.ravel().tolist()}
              for name, a in feeds.items()}
    env = dict(os.environ, NODE_PATH=os.path.join(NODE_DIR, "node_modules"))
    done = subprocess.run(["node", RUNNER], input=json.dumps({"model": model_path, "inputs": inputs}),
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    outputs = json.loads(done.stdout)
    return [np.array(t["data"], dtype=_DTYPES[t["type"]]).reshape(t["dims"]) for t in outputs.values()]
