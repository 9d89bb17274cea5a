#!/usr/bin/python3
"""Cart-pole in pure Python, trained through tcrl-server.

CartPole is the classic cart-pole of Barto, Sutton and Anderson (1983) with the constants,
Euler integration, limits and 500-step time limit of Gymnasium's CartPole-v1, in the
reset()/step() signature tcrl.train expects. Running this file creates a TC-DQN session,
trains it until the paper's rule (mean of the last 10 returns above 490) or the step
budget, keeping the best policy of its evaluation rounds (every --keep-best episodes),
evaluates that greedily and prints the session id, which the server keeps:

    build/bin/tcrl-server &
    PYTHONPATH=clients/python clients/python/examples/cartpole.py --seed 1
    clients/python/examples/plot_learning_curve.py SESSION curve.png
"""
import argparse
import math
import sys

import numpy as np

import tcrl


class CartPole:
    """CartPole-v1: obs (x, x_dot, theta, theta_dot); action 0 pushes left, 1 right;
    reward 1 per step; terminated when |x| > 2.4 or |theta| > 12 degrees; truncated at 500 steps."""

    gravity, mass_cart, mass_pole, half_length, force_mag, tau = 9.8, 1.0, 0.1, 0.5, 10.0, 0.02
    x_threshold, theta_threshold = 2.4, 12 * 2 * math.pi / 360
    max_steps = 500

    def __init__(self):
        self.rng = np.random.default_rng()
        self.state = np.zeros(4)
        self.t = 0

    def reset(self, seed=None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.state = self.rng.uniform(-0.05, 0.05, size=4)
        self.t = 0
        return self.state.astype(np.float32), {}

    def step(self, action):
        x, x_dot, theta, theta_dot = self.state
        force = self.force_mag if action == 1 else -self.force_mag
        total_mass = self.mass_cart + self.mass_pole
        pole_mass_length = self.mass_pole * self.half_length
        cos, sin = math.cos(theta), math.sin(theta)
        temp = (force + pole_mass_length * theta_dot ** 2 * sin) / total_mass
        theta_acc = (self.gravity * sin - cos * temp) / (
            self.half_length * (4.0 / 3.0 - self.mass_pole * cos ** 2 / total_mass))
        x_acc = temp - pole_mass_length * theta_acc * cos / total_mass
        self.state = np.array([x + self.tau * x_dot, x_dot + self.tau * x_acc,
                               theta + self.tau * theta_dot, theta_dot + self.tau * theta_acc])
        self.t += 1
        terminated = bool(abs(self.state[0]) > self.x_threshold or abs(self.state[2]) > self.theta_threshold)
        return self.state.astype(np.float32), 1.0, terminated, self.t >= self.max_steps, {}


def solved(result):
    """The paper's rule: the mean of the last 10 episode returns is above 490."""
    return result.episodes >= 10 and result.mean_last(10) > 490


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--endpoint", default="tcp://127.0.0.1:5555", help="tcrl-server endpoint")
    parser.add_argument("--algo", default="tc-dqn", choices=["tc-dqn", "dqn"], help="algorithm")
    parser.add_argument("--seed", type=int, default=1, help="seed of the agent and the environment")
    parser.add_argument("--steps", type=int, default=100_000, help="env step budget")
    parser.add_argument("--eval-episodes", type=int, default=5, help="greedy episodes after training")
    parser.add_argument("--keep-best", type=int, default=10,
                        help="an evaluation round every this many episodes; the evaluation acts with the best")
    args = parser.parse_args()
    try:
        with tcrl.Client(args.endpoint) as client:
            session = client.create_session(algo=args.algo, obs_dim=4, action={"n": 2}, seed=args.seed,
                                            name=f"python-cartpole-seed{args.seed}")
            result = tcrl.train(session, CartPole(), steps=args.steps, seed=args.seed, until=solved,
                                keep_best=args.keep_best, validation_episodes=10, validation_env=CartPole())
            eval_returns = tcrl.evaluate(session, CartPole(), args.eval_episodes, seed=args.seed + 1000)
    except tcrl.TcrlError as e:
        print(f"cartpole.py: {e}", file=sys.stderr)
        return 2
    print(f"session {session.id}: {'solved' if result.stopped_early else 'not solved'} after {result.steps} steps"
          f" ({result.episodes} episodes, {result.wall_s:.1f} s); kept the best policy (evaluation mean "
          f"{result.kept_best['mean_return']:.1f}); greedy returns {eval_returns}")
    return 0 if result.stopped_early else 1


if __name__ == "__main__":
    sys.exit(main())
