"""A session's exported greedy policy, as the portable tcrl-policy file and as ONNX, gives
the server's greedy actions without the server, for every kind of session. The ONNX file
runs through a numpy evaluator of its operators and through onnxruntime, a real runtime."""
import os
import subprocess
import sys

import numpy as np
import onnx
import pytest

import onnx_node
import tcrl
from onnx_numpy import run

PACKAGE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "clients", "python")


@pytest.fixture
def client(endpoint):
    with tcrl.Client(endpoint, timeout=10) as c:
        yield c

KINDS = {
    # a discrete session scaling raw signals by running statistics
    "discrete": dict(algo="tc-dqn", obs_dim=3, action={"n": 4},
                     config={"obs_scaling": "running", "learning_starts": 50, "batch": 16}),
    # a box session with declared ranges
    "box-range": dict(algo="tc-ddpg", obs_dim=3, action={"low": [0.0, -5.0], "high": [1.0, 5.0]},
                      config={"obs_scaling": "range", "obs_low": [-1e4, 0.0, 10.0], "obs_high": [1e4, 2e6, 30.0],
                              "learning_starts": 50, "batch": 16}),
    # a box session without scaling
    "box": dict(algo="ddpg", obs_dim=3, action={"low": [-2.0], "high": [2.0]},
                config={"learning_starts": 50, "batch": 16}),
    # a hybrid session (a set-point and two valves) scaling by running statistics
    "hybrid": dict(algo="tc-hybrid", obs_dim=3, action={"n": 5, "low": [-1.0, 0.0], "high": [1.0, 2.0]},
                   config={"obs_scaling": "running", "dqn_learning_starts": 50, "ddpg_learning_starts": 50,
                           "dqn_batch": 16, "ddpg_batch": 16}),
}


def raw_observations(kind, n, rng):
    if kind == "box":
        return rng.uniform(-3, 3, size=(n, 3))
    return np.column_stack([rng.uniform(-1.2e4, 1.2e4, n), rng.uniform(0, 2.2e6, n), rng.uniform(5, 35, n)])


def trained(client, kind):
    """A session after 300 steps of a made-up plant, so its nets and statistics moved."""
    session = client.create_session(seed=5, **KINDS[kind])
    rng = np.random.default_rng(9)
    obs = raw_observations(kind, 300, rng)
    session.step(obs[0], reset=True)
    for t in range(1, 300):
        session.step(obs[t], reward=float(-abs(obs[t, 0]) / 1e4), truncated=t % 100 == 0)
        if t % 100 == 0:
            session.step(obs[t], reset=True)
    return session


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_the_exported_policy_acts_as_the_server_does(client, kind, tmp_path):
    session = trained(client, kind)
    obs = raw_observations(kind, 1000, np.random.default_rng(17))
    server = session.act(obs, explore=False)
    policy = session.export()
    assert policy.algo == KINDS[kind]["algo"] and policy.env_steps == session.stats()["env_steps"]

    portable = tmp_path / "policy.json"
    policy.save(portable)
    loaded = tcrl.Policy.load(portable)  # what a BMS gateway runs: numpy only
    onnx_path = str(tmp_path / "policy.onnx")
    policy.to_onnx(onnx_path)
    model = onnx.load(onnx_path)
    onnx.checker.check_model(model)
    from_onnx = run(model, {"obs": obs.astype(np.float64)})
    # With onnxruntime at hand (scripts/setup.sh installs it), the ONNX file is run by it too.
    runs = [from_onnx]
    if onnx_node.missing() is None:
        runs.append(onnx_node.run(onnx_path, {"obs": obs.astype(np.float64)}))

    # float32 sums in another order may flip a near-tie of Q-values; nowhere else may they differ.
    if policy.output != "box":
        top2 = np.sort(_q_values(loaded, obs), axis=1)[:, -2:]
        clear = top2[:, 1] - top2[:, 0] > 1e-4
    if policy.output == "argmax":
        server = np.asarray(server)
        assert clear.sum() > 900
        for actions in [loaded.act(obs)] + [r[0] for r in runs]:
            assert np.array_equal(actions[clear], server[clear])
    elif policy.output == "box":
        for actions in [loaded.act(obs)] + [r[0] for r in runs]:
            np.testing.assert_allclose(actions, np.asarray(server), rtol=0, atol=1e-5)
    else:
        server_k = np.array([k for k, _ in server])
        server_box = np.stack([a for _, a in server])
        mine = loaded.act(obs)
        assert clear.sum() > 900 and len(set(server_k[clear])) > 1  # the choice varies across observations
        for k, box in [(np.array([k for k, _ in mine]), np.stack([a for _, a in mine]))] + [tuple(r) for r in runs]:
            assert np.array_equal(k[clear], server_k[clear])
            np.testing.assert_allclose(box[clear], server_box[clear], rtol=0, atol=1e-5)
    # One observation gives what the batch gave for it.
    one = loaded.act(obs[3])
    if policy.output == "hybrid":
        assert one[0] == server[3][0] and np.allclose(one[1], server[3][1], atol=1e-5)
    else:
        assert np.allclose(np.asarray(one), np.asarray(server)[3], atol=1e-5)


def _q_values(policy, obs):
    h = policy.scaled(obs).astype(np.float64)
    for weight, bias, activation in policy.layers:
        h = h @ weight + bias
        h = np.maximum(h, 0) if activation == "relu" else np.tanh(h) if activation == "tanh" else h
    return h


@pytest.mark.skipif(onnx_node.missing() is not None, reason=f"no ONNX runtime: {onnx_node.missing()}")
def test_onnxruntime_loads_and_runs_an_exported_hybrid_policy(client, tmp_path):
    session = trained(client, "hybrid")
    obs = raw_observations("hybrid", 50, np.random.default_rng(3))
    path = str(tmp_path / "policy.onnx")
    session.export().to_onnx(path)
    k, box = onnx_node.run(path, {"obs": obs})
    assert k.dtype == np.int64 and k.shape == (50,) and box.shape == (50, 2)
    assert np.isfinite(box).all() and ((box >= [-1.0, 0.0]) & (box <= [1.0, 2.0])).all()


def test_a_policy_file_is_refused_when_it_is_not_one(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text('{"format": "something-else", "version": 1}')
    with pytest.raises(ValueError, match="tcrl-policy"):
        tcrl.Policy.load(bad)


def test_the_command_line_exports_onnx_and_the_portable_file(client, endpoint, tmp_path):
    session = trained(client, "discrete")
    env = dict(os.environ, PYTHONPATH=PACKAGE)
    for name in ("out.onnx", "out.json"):
        done = subprocess.run([sys.executable, "-m", "tcrl", "--endpoint", endpoint, "export", session.id,
                               str(tmp_path / name)], capture_output=True, text=True, env=env, timeout=60)
        assert done.returncode == 0, done.stderr
    onnx.checker.check_model(onnx.load(str(tmp_path / "out.onnx")))
    policy = tcrl.Policy.load(tmp_path / "out.json")
    obs = raw_observations("discrete", 50, np.random.default_rng(3))
    assert np.array_equal(run(onnx.load(str(tmp_path / "out.onnx")), {"obs": obs})[0], policy.act(obs))
    missing = subprocess.run([sys.executable, "-m", "tcrl", "--endpoint", endpoint, "export", "0000000000000000",
                              str(tmp_path / "none.onnx")], capture_output=True, text=True, env=env, timeout=60)
    assert missing.returncode == 1 and "0000000000000000" in missing.stderr
