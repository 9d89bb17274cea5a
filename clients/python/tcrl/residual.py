"""Learning a correction to the plant's incumbent controller, as the C++ clients'
``--residual`` does: a wrapper around a Gymnasium-style env whose observation has the
incumbent's action appended and whose action is an offset on top of the incumbent's.

    plant = tcrl.Residual(env, incumbent=my_rule, obs_dim=7, action={"n": 5, "low": [-1, -1], "high": [1, 1]})
    session = client.create_session(algo="tc-hybrid", obs_dim=plant.obs_dim, action=plant.action, preset="building-15min")
    tcrl.train(session, plant, steps=50_000)

A discrete choice moves the incumbent's by -1, 0 or +1 (the residual session's choices
0, 1, 2, clamped to the plant's range); a continuous action adds at most half its range
either way (clamped to the plant's bounds). So a residual that does not move runs the
incumbent's day exactly. ``info["applied_action"]`` of each step is what the plant received.
"""
import math

import numpy as np

MAX_DISCRETE_OFFSET = 1
CONTINUOUS_REACH = 0.5  # of each continuous action's range, either way


class Residual:
    """``env`` with its incumbent controller inside. ``incumbent(obs)`` returns the
    plant's action for an observation: an int, a sequence of floats, or for a hybrid plant
    a (choice, sequence) tuple. ``obs_dim`` and ``action`` describe the plant as
    ``create_session`` takes them; ``self.obs_dim`` and ``self.action`` are what the
    residual session is created with."""

    def __init__(self, env, incumbent, obs_dim, action):
        if not callable(incumbent):
            raise TypeError("incumbent must be a callable: observation -> the plant's action")
        if not (isinstance(obs_dim, int) and obs_dim >= 1):
            raise ValueError(f"obs_dim must be an integer >= 1, got {obs_dim!r}")
        if not isinstance(action, dict) or not ({"n"} <= set(action) or {"low", "high"} <= set(action)):
            raise ValueError('action must be {"n": k}, {"low": [...], "high": [...]} or all three, as create_session '
                             f"takes it; got {action!r}")
        self.env, self.incumbent = env, incumbent
        self._n = int(action["n"]) if "n" in action else 0
        self._low = np.asarray(action.get("low", []), dtype=np.float64)
        self._high = np.asarray(action.get("high", []), dtype=np.float64)
        if self._low.shape != self._high.shape or np.any(self._low >= self._high):
            raise ValueError("action's low and high must be of one length, each low below its high")
        self._plant_obs_dim = obs_dim
        self.obs_dim = obs_dim + (1 if self._n else 0) + len(self._low)
        self.action = {}
        if self._n:
            self.action["n"] = 2 * MAX_DISCRETE_OFFSET + 1
        if len(self._low):
            reach = CONTINUOUS_REACH * (self._high - self._low)
            self.action["low"], self.action["high"] = (-reach).tolist(), reach.tolist()
        self._incumbent_action = None

    def reset(self, seed=None):
        obs, info = self.env.reset(seed=seed) if seed is not None else self.env.reset()
        return self._observe(obs), info

    def step(self, residual):
        applied = self.plant_action(self._incumbent_action, residual)
        obs, reward, terminated, truncated, info = self.env.step(applied)
        info = dict(info or {}, applied_action=applied)
        return self._observe(obs), reward, terminated, truncated, info

    def obs_ranges(self, low, high):
        """``(obs_low, obs_high)`` for the residual session from the plant's signals' ranges
        (``obs_dim`` values each): the incumbent's action's ranges appended, its choices
        0..n-1 and then its bounds, as the C++ clients' ``--residual`` does. For a session
        with ``obs_scaling="range"``."""
        low, high = [float(v) for v in low], [float(v) for v in high]
        if len(low) != self._plant_obs_dim or len(high) != self._plant_obs_dim:
            raise ValueError(f"low and high must have the plant's {self._plant_obs_dim} values each, "
                             f"got {len(low)} and {len(high)}")
        extra_low = ([0.0] if self._n else []) + self._low.tolist()
        extra_high = ([float(self._n - 1)] if self._n else []) + self._high.tolist()
        return low + extra_low, high + extra_high

    def plant_action(self, incumbent, residual):
        """The incumbent's action moved by ``residual``, inside the plant's bounds, in the
        form the plant takes (int, float32 array, or a (choice, array) tuple)."""
        choice, values = self._split(residual, "the residual", 2 * MAX_DISCRETE_OFFSET + 1)
        inc_choice, inc_values = self._split(incumbent, "incumbent(obs)", self._n)
        out_choice = min(max(inc_choice + choice - MAX_DISCRETE_OFFSET, 0), self._n - 1) if self._n else None
        out_values = np.clip(inc_values + values, self._low, self._high).astype(np.float32) if len(self._low) else None
        if self._n and len(self._low):
            return out_choice, out_values
        return out_choice if self._n else out_values

    def _observe(self, obs):
        self._incumbent_action = self.incumbent(obs)
        choice, values = self._split(self._incumbent_action, "incumbent(obs)", self._n)
        extra = ([float(choice)] if self._n else []) + [float(v) for v in values]
        return np.concatenate([np.asarray(obs, dtype=np.float64).ravel(), np.asarray(extra, dtype=np.float64)])

    def _split(self, action, what, n):
        """(choice, continuous values) of an action of this plant's kind with n choices; a
        clear error otherwise."""
        if self._n and len(self._low):
            if not (isinstance(action, (tuple, list)) and len(action) == 2):
                raise TypeError(f"{what} must be a (choice, values) pair for a hybrid plant, got {action!r}")
            choice, values = action
        elif self._n:
            choice, values = action, []
        else:
            choice, values = 0, action
        if self._n and not (isinstance(choice, (int, np.integer)) and 0 <= int(choice) < n):
            raise ValueError(f"{what}'s choice must be an integer in [0, {n - 1}], got {choice!r}")
        values = np.asarray(values, dtype=np.float64).ravel()
        if len(values) != len(self._low) or not all(math.isfinite(v) for v in values):
            raise ValueError(f"{what} must have {len(self._low)} finite continuous values, got {values.tolist()!r}")
        return int(choice), values
