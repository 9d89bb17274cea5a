#!/usr/bin/python3
"""Writes the protocol test vectors: NAME.msgpack (the bytes on the wire) beside NAME.json
(the decoded value). In JSON, a float32 bin is {"$bin_f32": [values]}.

Usage: proto/vectors/make_vectors.py   (rewrites proto/vectors/*.msgpack and *.json)
The C++ codec tests and the Python package's tests both check every pair.
"""
import json
import os
import struct

import msgpack

HERE = os.path.dirname(os.path.abspath(__file__))


class F32:
    def __init__(self, values):
        self.values = values


def to_wire(v):
    if isinstance(v, F32):
        return struct.pack("<%df" % len(v.values), *v.values)
    if isinstance(v, dict):
        return {k: to_wire(x) for k, x in v.items()}
    if isinstance(v, list):
        return [to_wire(x) for x in v]
    return v


def to_json(v):
    if isinstance(v, F32):
        return {"$bin_f32": v.values}
    if isinstance(v, dict):
        return {k: to_json(x) for k, x in v.items()}
    if isinstance(v, list):
        return [to_json(x) for x in v]
    return v


VECTORS = {
    "hello_request": {"v": 1, "op": "hello", "id": 1},
    # A default tcrl-server's hello (tests/service/test_robustness.cpp holds its fields, ops
    # and algos to a live server's).
    "hello_reply": {"v": 1, "id": 1, "ok": True, "server": "tcrl", "version": "0.16.0", "protocol": 1,
                    "algos": ["tc-dqn", "dqn", "tc-ddpg", "ddpg", "tc-hybrid", "hybrid", "mpc"],
                    "ops": ["hello", "create", "act", "step", "observe", "stats", "save", "list", "close", "end_stream",
                            "export", "configure", "train_offline"],
                    "learner": "async", "learner_threads": 1, "long_step_threads": 1, "curve": False, "client": None,
                    "limits": {"max_message_bytes": 1048576, "max_reply_bytes": 4194304, "max_unread_replies": 64,
                               "max_sessions": 64, "max_actors_per_session": 256, "max_batch": 4096,
                               "max_learner_lag": 64, "max_session_mb": 2048, "max_total_mb": 16384,
                               "max_abs_value": 1000000.0}},
    "create_discrete": {"v": 1, "op": "create", "id": 2, "algo": "tc-dqn", "obs_dim": 4, "action": {"n": 2},
                        "seed": 1, "config": {"lr": 0.001, "hidden": [64, 64], "loss": "mse", "double_dqn": False},
                        "name": "cooling-setpoints"},
    "create_box": {"v": 1, "op": "create", "id": 3, "algo": "tc-ddpg", "obs_dim": 3,
                   "action": {"low": [-2.0], "high": [2.0]}, "seed": 7},
    "create_reply": {"v": 1, "id": 2, "ok": True, "session": "9f2c4e01a7b3d655"},
    "act_array": {"v": 1, "op": "act", "id": 4, "session": "9f2c4e01a7b3d655", "obs": [0.01, -0.5, 0.25, 1.5],
                  "explore": True},
    "act_bin": {"v": 1, "op": "act", "id": 5, "session": "9f2c4e01a7b3d655", "obs": F32([0.5, -1.25, 2.0, 0.0]),
                "explore": False},
    "act_batch": {"v": 1, "op": "act", "id": 6, "session": "9f2c4e01a7b3d655",
                  "obs": [[0.0, 0.0, 0.0, 0.0], F32([1.0, 2.0, 3.0, 4.0])]},
    "act_reply_discrete": {"v": 1, "id": 4, "ok": True, "action": 1},
    "act_reply_batch_box": {"v": 1, "id": 6, "ok": True, "action": [[0.5], [-1.75]]},
    "step_reset": {"v": 1, "op": "step", "id": 7, "session": "9f2c4e01a7b3d655", "actor": "a1",
                   "obs": F32([0.0, 0.5, -0.25, 0.125]), "reset": True},
    "step": {"v": 1, "op": "step", "id": 8, "session": "9f2c4e01a7b3d655", "actor": "a1",
             "obs": [0.01, 0.2, -0.03, -0.4], "reward": 1.0, "terminated": False, "truncated": False},
    "step_seq": {"v": 1, "op": "step", "id": 12, "session": "9f2c4e01a7b3d655", "actor": "a1",
                 "obs": F32([0.125, 0.25, -0.375, -0.5]), "reward": 1.0, "seq": 42},
    "step_reply_repeated": {"v": 1, "id": 12, "ok": True, "action": 0, "repeated": True},
    "step_reply_episode_end": {"v": 1, "id": 9, "ok": True, "episode_return": 500.0, "episode_length": 500,
                               "action": None},
    "observe": {"v": 1, "op": "observe", "id": 10, "session": "9f2c4e01a7b3d655",
                "transitions": [{"obs": [1.0, 0.0, 0.5], "action": [0.25], "reward": -3.5,
                                 "next_obs": [0.9, 0.1, 0.75], "terminated": False, "truncated": True}]},
    "stats_request": {"v": 1, "op": "stats", "id": 11, "session": "9f2c4e01a7b3d655"},
    "stats_reply": {"v": 1, "id": 11, "ok": True,
                    "stats": {"gradient_steps": 900, "target_updates": 30, "skipped_target_updates": 0,
                              "nonfinite_steps": 0, "last_td_loss": 0.125, "last_tc_loss": 0.0625, "nets_finite": True,
                              "epsilon": 0.05, "env_steps": 1900,
                              "episodes": 12, "returns": [21.0, 35.0, 500.0], "actors": 1,
                              "pending_transitions": 0, "algo": "tc-dqn", "name": "cooling-setpoints",
                              "inputs": {"obs_scaling": "running", "reward_scale": 0.01, "obs_count": 1900,
                                         "obs_frozen": False, "obs_mean": [21.5, 3.1e6], "obs_std": [1.25, 4.0e5]}}},
    "list_request": {"v": 1, "op": "list", "id": 12},
    "close_request": {"v": 1, "op": "close", "id": 14, "session": "9f2c4e01a7b3d655"},
    "close_reply": {"v": 1, "id": 14, "ok": True, "session": "9f2c4e01a7b3d655",
                    "kept": "/var/lib/tcrl/closed/9f2c4e01a7b3d655.ckpt"},
    "close_discard": {"v": 1, "op": "close", "id": 18, "session": "9f2c4e01a7b3d655", "discard": True},
    "end_stream_request": {"v": 1, "op": "end_stream", "id": 19, "session": "9f2c4e01a7b3d655", "actor": "a1"},
    "end_stream_reply": {"v": 1, "id": 19, "ok": True, "session": "9f2c4e01a7b3d655", "actor": "a1", "ended": True},
    "export_request": {"v": 1, "op": "export", "id": 20, "session": "9f2c4e01a7b3d655"},
    "export_reply": {"v": 1, "id": 20, "ok": True,
                     "policy": {"format": "tcrl-policy", "version": 1, "session": "9f2c4e01a7b3d655", "algo": "tc-ddpg",
                                "obs_dim": 2, "env_steps": 1900, "action": {"low": [0.0], "high": [1.0]},
                                "inputs": {"obs_scaling": "range", "offset": [20.0, 1e6], "scale": [10.0, 1e6],
                                           "clip": 10.0},
                                "layers": [{"n_in": 2, "n_out": 1, "weight": F32([0.5, -0.25]), "bias": F32([0.125]),
                                            "activation": "tanh"}],
                                "output": "box"}},
    # A hybrid session: a set-point from 5 and two valve openings (the paper's Pseudo-Code 1).
    "create_hybrid": {"v": 1, "op": "create", "id": 21, "algo": "tc-hybrid", "obs_dim": 6,
                      "action": {"n": 5, "low": [-1.0, -1.0], "high": [1.0, 1.0]}, "seed": 3,
                      "config": {"condition_on_discrete": True, "ddpg_noise_sigma": 0.2}},
    "step_reply_hybrid": {"v": 1, "id": 22, "ok": True, "action": {"discrete": 2, "continuous": [0.25, -0.5]}},
    "observe_hybrid": {"v": 1, "op": "observe", "id": 23, "session": "9f2c4e01a7b3d655",
                       "transitions": [{"obs": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
                                        "action": {"discrete": 4, "continuous": [1.0, 0.0]}, "reward": -0.75,
                                        "next_obs": [0.2, 0.2, 0.3, 0.4, 0.5, 0.6], "terminated": False,
                                        "truncated": False}]},
    # Shadow mode and guard rails: the action the plant received, limits, a safe range.
    "step_applied": {"v": 1, "op": "step", "id": 24, "session": "9f2c4e01a7b3d655", "actor": "plant",
                     "obs": [22.5, 23.1, 30.0, 20.0, 0.24, 0.0, 1.0], "reward": -1.5, "seq": 43,
                     "applied_action": {"discrete": 2, "continuous": [0.0, 0.5]}},
    # An mpc session's step with the forecast of its exogenous observations (two, two steps ahead).
    "step_forecast": {"v": 1, "op": "step", "id": 25, "session": "9f2c4e01a7b3d655", "actor": "plant",
                      "obs": [22.5, 23.1, 30.0, 20.0, 0.24, 0.0, 1.0], "reward": -1.5,
                      "forecast": [[0.24, 0.26], [0.31, 0.5]]},
    # The same with the incumbent's action for the planner to weigh.
    "step_incumbent": {"v": 1, "op": "step", "id": 26, "session": "9f2c4e01a7b3d655", "actor": "plant",
                       "obs": [22.5, 23.1, 30.0, 20.0, 0.24, 0.0, 1.0], "reward": -1.5,
                       "forecast": [[0.24, 0.26], [0.31, 0.5]],
                       "incumbent_action": {"discrete": 1, "continuous": [0.25, 0.5]}},
    "step_reply_fallback": {"v": 1, "id": 24, "ok": True, "action": {"discrete": 1, "continuous": [0.25, 0.5]},
                            "fallback": True},
    "create_guarded": {"v": 1, "op": "create", "id": 25, "algo": "tc-hybrid", "obs_dim": 7,
                       "action": {"n": 5, "low": [-1.0, -1.0], "high": [1.0, 1.0]},
                       "guards": {"action_low": [-0.8, -0.8], "max_change": [0.5, 0.5], "discrete_low": 1,
                                  "min_steps_between_changes": 4,
                                  "safe_ranges": [{"obs": 0, "low": 19.0, "high": 26.0}], "fallback_hold_steps": 2}},
    "configure_guards": {"v": 1, "op": "configure", "id": 26, "session": "9f2c4e01a7b3d655",
                         "guards": {"max_change": [0.25, 0.25]}},
    # Evaluation rounds and the kept best policy.
    "step_evaluation": {"v": 1, "op": "step", "id": 27, "session": "9f2c4e01a7b3d655", "actor": "cartpole-311",
                        "obs": [0.01, -0.02, 0.03, 0.0], "reset": True, "seq": 90, "evaluation": 5},
    "step_reply_evaluation": {"v": 1, "id": 28, "ok": True, "action": None, "episode_return": 500.0,
                              "episode_length": 500,
                              "evaluation": {"episode": 5, "episodes": 5, "mean_return": 487.4, "kept": True}},
    "configure_rollback": {"v": 1, "op": "configure", "id": 29, "session": "9f2c4e01a7b3d655", "rollback": "acting"},
    "train_offline_request": {"v": 1, "op": "train_offline", "id": 31, "session": "9f2c4e01a7b3d655",
                              "gradient_steps": 20000},
    "train_offline_reply": {"v": 1, "id": 31, "ok": True, "session": "9f2c4e01a7b3d655", "time": 1781049700.3,
                            "env_steps": 35040,
                            "changes": [{"name": "train_offline", "from": "0",
                                         "to": "20000 gradient steps (owed now: 20000)"}],
                            "learning": True, "gradient_steps_owed": 20000},
    "export_best": {"v": 1, "op": "export", "id": 30, "session": "9f2c4e01a7b3d655", "policy": "best"},
    "save_request": {"v": 1, "op": "save", "id": 17, "session": "9f2c4e01a7b3d655"},
    "save_reply": {"v": 1, "id": 17, "ok": True, "session": "9f2c4e01a7b3d655",
                   "path": "/var/lib/tcrl/9f2c4e01a7b3d655.ckpt", "env_steps": 1900},
    "list_reply": {"v": 1, "id": 12, "ok": True,
                   "sessions": [{"session": "9f2c4e01a7b3d655", "algo": "tc-dqn", "name": "cooling-setpoints",
                                 "obs_dim": 4, "env_steps": 1024, "episodes": 7}]},
    "error_reply": {"v": 1, "id": 13, "ok": False,
                    "error": {"code": "bad_field", "message": "obs has 3 values, expected 4"}},
    "error_reply_no_id": {"v": 1, "id": None, "ok": False,
                          "error": {"code": "bad_message", "message": "message body must be a msgpack map, got an array"}},
    # v must be the integer 1: a float or a string is bad_version, as any other value.
    "hello_version_float": {"v": 1.0, "op": "hello", "id": 14},
    "hello_version_string": {"v": "1", "op": "hello", "id": 15},
    "bad_version_reply": {"v": 1, "id": 14, "ok": False,
                          "error": {"code": "bad_version",
                                    "message": "protocol version 1.000000 is not supported: this server speaks 1 (the integer)"}},
    # Too many requests waiting for one session's learner: limit, with a retry hint.
    "limit_reply_retry": {"v": 1, "id": 16, "ok": False,
                          "error": {"code": "limit", "retry_after_ms": 100,
                                    "message": "4 requests already wait for session 9f2c4e01a7b3d655's learner "
                                               "(the limit is --max-actors-per-session); retry when one is answered"}},
}


def main():
    for name, value in VECTORS.items():
        with open(os.path.join(HERE, name + ".msgpack"), "wb") as f:
            f.write(msgpack.packb(to_wire(value), use_bin_type=True))
        with open(os.path.join(HERE, name + ".json"), "w") as f:
            json.dump(to_json(value), f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
