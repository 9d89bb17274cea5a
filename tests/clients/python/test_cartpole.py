"""The pure-Python cart-pole example: exact to the golden CartPole-v1 trajectories, and a
TC-DQN session it drives through tcrl-server solves it."""
import json
import os

import numpy as np

import tcrl
from cartpole import CartPole, solved

GOLDEN = os.path.join(os.path.dirname(__file__), "..", "..", "envs", "golden", "cartpole.jsonl")


def test_cartpole_follows_the_golden_trajectories():
    """Up to each trajectory's end: stepping on after it is Gymnasium's undefined case."""
    for line in open(GOLDEN):
        case = json.loads(line)
        env = CartPole()
        env.reset()
        env.state = np.array(case["initial_state"], dtype=float)
        for i, action in enumerate(case["actions"]):
            obs, reward, terminated, truncated, _ = env.step(action)
            assert np.allclose(env.state, case["states"][i], rtol=0, atol=1e-9)
            assert np.allclose(obs, case["observations"][i], rtol=1e-6, atol=1e-6)
            assert (reward, terminated, truncated) == (case["rewards"][i], case["terminated"][i], case["truncated"][i])
            if terminated or truncated:
                break


def test_reset_is_seeded_and_small():
    a, b = CartPole(), CartPole()
    assert np.array_equal(a.reset(seed=4)[0], b.reset(seed=4)[0])
    assert np.all(np.abs(a.reset()[0]) <= 0.05)


def test_a_python_driven_tc_dqn_session_solves_cartpole(endpoint):
    # Seed 1 solves at about 36 000 steps with the sync learner (and about 40 000 async);
    # the budget leaves room for another CPU's rounding to change the trajectory.
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=1)
        result = tcrl.train(session, CartPole(), steps=100_000, seed=1, until=solved, progress=False)
        assert result.stopped_early, f"not solved in {result.steps} steps; last-10 mean {result.mean_last(10)}"
        assert result.mean_last(10) > 490
        assert session.stats()["returns"] == result.returns
