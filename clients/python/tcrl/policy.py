"""A trained greedy policy that runs without a server: for a building management system,
a PLC gateway or a notebook, with numpy alone.

Get one from ``Session.export()`` (or ``tcrl export SESSION out.json`` on the command
line), save it with ``save(path)`` as the portable tcrl-policy file (JSON; docs/EXPORT.md
in the tcrl repository documents every field), load it with ``Policy.load(path)`` and
call ``act(obs)``. ``to_onnx(path)`` writes the same policy as an ONNX model.

What act computes is what the server's ``act(obs, explore=False)`` computes: the session's
input scaling as it was at export (running statistics frozen), in float64; the net in
float32; then the greedy action (the index of the largest Q-value, the first on a tie) or
the actor's output mapped into the action box.
"""
import json

import numpy as np

FORMAT = "tcrl-policy"
VERSION = 1
_ACTIVATIONS = {"relu": lambda h: np.maximum(h, np.float32(0)), "tanh": np.tanh, "identity": lambda h: h}


class Policy:
    """A greedy policy: input scaling, the acting net's layers, and the output rule."""

    def __init__(self, description):
        """``description`` is the dict the export op replies with, or a loaded file's; raises
        ValueError when it is not a tcrl-policy of a version this package reads."""
        if description.get("format") != FORMAT or description.get("version") != VERSION:
            raise ValueError(f"not a {FORMAT} version {VERSION} description: format {description.get('format')!r}, "
                             f"version {description.get('version')!r}")
        self.algo = description["algo"]
        self.obs_dim = int(description["obs_dim"])
        self.session = description.get("session")
        self.env_steps = description.get("env_steps")
        # the kept best policy's evaluation round: its mean_return and episodes; None otherwise
        self.evaluation = description.get("evaluation")
        self.action = dict(description["action"])
        self.output = description["output"]
        inputs = description["inputs"]
        self.obs_scaling = inputs["obs_scaling"]
        self.offset = np.asarray(inputs["offset"], dtype=np.float64)
        self.scale = np.asarray(inputs["scale"], dtype=np.float64)
        self.clip = None if inputs["clip"] is None else float(inputs["clip"])
        self.layers = _layers(description["layers"])
        # hybrid: layers is the Q-net; box_layers the actor, whose input is the scaled
        # observation followed, with condition_on_discrete, by the choice one-hot.
        self.box_layers = _layers(description["box_layers"]) if self.output == "hybrid" else []
        self.condition_on_discrete = bool(description.get("condition_on_discrete", False))
        if self.output not in ("argmax", "box", "hybrid") or self.layers[0][0].shape[0] != self.obs_dim:
            raise ValueError(f"output {self.output!r} or the first layer does not fit obs_dim {self.obs_dim}")
        if self.output != "argmax":
            low = np.asarray(self.action["low"], dtype=np.float32)
            high = np.asarray(self.action["high"], dtype=np.float32)
            self._low, self._high = low, high
            self._center, self._half = (high + low) / np.float32(2), (high - low) / np.float32(2)

    @classmethod
    def load(cls, path):
        """Reads a tcrl-policy file written by save()."""
        with open(path, encoding="utf-8") as f:
            return cls(json.load(f))

    def save(self, path):
        """Writes the portable tcrl-policy file (JSON): weights as nested lists, each float32
        written so that it reads back exactly."""
        description = {"format": FORMAT, "version": VERSION, "session": self.session, "algo": self.algo,
                       "obs_dim": self.obs_dim, "env_steps": self.env_steps, "action": self.action,
                       "inputs": {"obs_scaling": self.obs_scaling, "offset": self.offset.tolist(),
                                  "scale": self.scale.tolist(), "clip": self.clip},
                       "layers": _layers_to_json(self.layers), "output": self.output}
        if self.evaluation is not None:
            description["evaluation"] = self.evaluation
        if self.output == "hybrid":
            description["box_layers"] = _layers_to_json(self.box_layers)
            description["condition_on_discrete"] = self.condition_on_discrete
        with open(path, "w", encoding="utf-8") as f:
            json.dump(description, f)
            f.write("\n")

    def scaled(self, obs):
        """The net's float32 inputs for raw observations (rows of obs_dim values)."""
        x = np.asarray(obs, dtype=np.float64).reshape(-1, self.obs_dim)
        if self.clip is None:
            return x.astype(np.float32)
        return np.clip((x - self.offset) / self.scale, -self.clip, self.clip).astype(np.float32)

    def act(self, obs):
        """The greedy action for one observation (an int, a float32 array, or for a hybrid
        policy the tuple (k, float32 array)), or actions for a batch (a 2-D array of
        observations: an int64 array, rows of float32, or a list of tuples)."""
        x = np.asarray(obs, dtype=np.float64)
        single = x.ndim == 1
        if x.shape[-1] != self.obs_dim or x.ndim not in (1, 2):
            raise ValueError(f"obs must have {self.obs_dim} values per row, got shape {x.shape}")
        scaled = self.scaled(x)
        h = _forward(self.layers, scaled)
        if self.output == "argmax":
            actions = np.argmax(h, axis=1)
            return int(actions[0]) if single else actions.astype(np.int64)
        if self.output == "hybrid":
            choices = np.argmax(h, axis=1)
            actor_input = scaled
            if self.condition_on_discrete:
                one_hot = np.eye(int(self.action["n"]), dtype=np.float32)[choices]
                actor_input = np.concatenate([scaled, one_hot], axis=1)
            boxes = self._box(_forward(self.box_layers, actor_input))
            pairs = [(int(k), a) for k, a in zip(choices, boxes)]
            return pairs[0] if single else pairs
        a = self._box(h)
        return a[0] if single else a

    def _box(self, u):
        a = self._center + self._half * u
        a = np.where(np.isfinite(a), a, self._center)  # as the server: never a non-finite action
        return np.clip(a, self._low, self._high).astype(np.float32)

    def to_onnx(self, path):
        """Writes the policy as an ONNX model (opset 13, checked with onnx.checker): input
        ``obs`` (float64, rows of obs_dim raw values), output ``action`` (int64 indices, or
        float32 rows in the box; a hybrid policy has the outputs ``discrete`` and
        ``continuous``). Needs the onnx package (Debian: python3-onnx)."""
        from .policy_onnx import onnx_model
        import onnx
        model = onnx_model(self)
        onnx.checker.check_model(model)
        onnx.save(model, path)
        return model

    def __repr__(self):
        return f"tcrl.Policy(algo={self.algo!r}, obs_dim={self.obs_dim}, output={self.output!r})"


def _layers(described):
    layers = []
    for layer in described:
        n_in, n_out = int(layer["n_in"]), int(layer["n_out"])
        weight, bias = _floats(layer["weight"]), _floats(layer["bias"])
        if weight.size != n_in * n_out or bias.size != n_out or layer["activation"] not in _ACTIVATIONS:
            raise ValueError(f"layer {len(layers)} does not match its n_in {n_in} and n_out {n_out}")
        layers.append((weight.reshape(n_in, n_out), bias.reshape(1, n_out), layer["activation"]))
    return layers


def _layers_to_json(layers):
    return [{"n_in": w.shape[0], "n_out": w.shape[1], "weight": w.astype(float).tolist(),
             "bias": b.ravel().astype(float).tolist(), "activation": act} for w, b, act in layers]


def _forward(layers, h):
    for weight, bias, activation in layers:
        h = _ACTIVATIONS[activation](h @ weight + bias).astype(np.float32)
    return h


def _floats(value):
    """float32 values from a bin (the export reply) or a list (a saved file)."""
    if isinstance(value, (bytes, bytearray)):
        return np.frombuffer(value, dtype="<f4").astype(np.float32)
    return np.asarray(value, dtype=np.float32)
