#!/usr/bin/python3
"""The README's ten lines: train TC-DQN on cart-pole through the tcrl-server at
$TCRL_ENDPOINT (default tcp://127.0.0.1:5555)."""
import tcrl
from cartpole import CartPole

with tcrl.Client(timeout=3.0, retries=3) as client:
    with client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=1) as session:
        result = tcrl.train(session, CartPole(), steps=100_000, seed=1, until=lambda r: r.mean_last(10) > 490)
        print(f"{result.steps} steps, last 10 returns {result.returns[-10:]}")
        print("greedy returns", tcrl.evaluate(session, CartPole(), episodes=5))
