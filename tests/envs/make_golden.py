#!/usr/bin/python3
"""Writes golden trajectories for CartPole-v1 and Pendulum-v1, computed here in Python
from Gymnasium's published equations (an implementation independent of the C++ one).

Usage: tests/envs/make_golden.py  (rewrites tests/envs/golden/*.jsonl)

Each line: {"initial_state", "actions", "states", "observations", "rewards",
"terminated", "truncated"}; states are after each action.
"""
import json
import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))


def cartpole_run(state, actions):
    gravity, masscart, masspole, length, force_mag, tau = 9.8, 1.0, 0.1, 0.5, 10.0, 0.02
    total_mass = masspole + masscart
    polemass_length = masspole * length
    theta_threshold = 12 * 2 * math.pi / 360
    x_threshold = 2.4
    x, x_dot, theta, theta_dot = state
    out = {k: [] for k in ("states", "observations", "rewards", "terminated", "truncated")}
    steps_beyond = None
    for i, action in enumerate(actions):
        force = force_mag if action == 1 else -force_mag
        costheta, sintheta = math.cos(theta), math.sin(theta)
        temp = (force + polemass_length * theta_dot**2 * sintheta) / total_mass
        thetaacc = (gravity * sintheta - costheta * temp) / (
            length * (4.0 / 3.0 - masspole * costheta**2 / total_mass))
        xacc = temp - polemass_length * thetaacc * costheta / total_mass
        x = x + tau * x_dot
        x_dot = x_dot + tau * xacc
        theta = theta + tau * theta_dot
        theta_dot = theta_dot + tau * thetaacc
        terminated = bool(x < -x_threshold or x > x_threshold or
                          theta < -theta_threshold or theta > theta_threshold)
        if not terminated:
            reward = 1.0
        elif steps_beyond is None:
            steps_beyond = 0
            reward = 1.0
        else:
            steps_beyond += 1
            reward = 0.0
        out["states"].append([x, x_dot, theta, theta_dot])
        out["observations"].append([x, x_dot, theta, theta_dot])
        out["rewards"].append(reward)
        out["terminated"].append(terminated)
        out["truncated"].append(i + 1 >= 500)
    return out


def angle_normalize(x):
    return ((x + math.pi) % (2 * math.pi)) - math.pi


def pendulum_run(state, actions):
    max_speed, max_torque, dt, g, m, l = 8.0, 2.0, 0.05, 10.0, 1.0, 1.0
    th, thdot = state
    out = {k: [] for k in ("states", "observations", "rewards", "terminated", "truncated")}
    for i, a in enumerate(actions):
        u = min(max(a, -max_torque), max_torque)
        costs = angle_normalize(th) ** 2 + 0.1 * thdot**2 + 0.001 * (u**2)
        newthdot = thdot + (3 * g / (2 * l) * math.sin(th) + 3.0 / (m * l**2) * u) * dt
        newthdot = min(max(newthdot, -max_speed), max_speed)
        newth = th + newthdot * dt
        th, thdot = newth, newthdot
        out["states"].append([th, thdot])
        out["observations"].append([math.cos(th), math.sin(th), thdot])
        out["rewards"].append(-costs)
        out["terminated"].append(False)
        out["truncated"].append(i + 1 >= 200)
    return out


def write(name, cases, run):
    with open(os.path.join(HERE, "golden", name), "w") as f:
        for initial_state, actions in cases:
            line = {"initial_state": initial_state, "actions": actions}
            line.update(run(initial_state, actions))
            f.write(json.dumps(line) + "\n")


def main():
    rng = random.Random(20211213)
    cart = [
        ([0.0, 0.0, 0.0, 0.0], [1, 0] * 30),
        ([0.01, -0.02, 0.03, -0.04], [1] * 40),          # pushed right until it falls, and past
        ([-0.04, 0.03, -0.02, 0.01], [0] * 40),
        ([0.0, 0.0, 0.0, 0.0], [1, 0] * 260),             # balanced to the 500-step limit
        ([2.3, 1.0, 0.1, 0.5], [1, 1, 1, 0, 0]),          # starts near the edge
    ]
    cart += [([rng.uniform(-0.05, 0.05) for _ in range(4)], [rng.randint(0, 1) for _ in range(60)])
             for _ in range(5)]
    pend = [
        ([math.pi, 0.0], [0.0] * 50),
        ([0.5, -0.3], [2.0] * 50),
        ([-2.0, 1.0], [5.0, -7.5, 100.0, -3.0, 2.5] * 20),   # out-of-range torques are clipped
        ([3.0, 7.9], [2.0] * 80),                             # speed clipping at 8
        ([0.1, 0.0], [rng.uniform(-3, 3) for _ in range(210)]),  # past the 200-step limit
        ([-7.0, -0.5], [-2.0] * 40),                          # angle outside [-pi, pi]
    ]
    pend += [([rng.uniform(-math.pi, math.pi), rng.uniform(-1, 1)],
              [rng.uniform(-4, 4) for _ in range(60)]) for _ in range(4)]
    write("cartpole.jsonl", cart, cartpole_run)
    write("pendulum.jsonl", pend, pendulum_run)


if __name__ == "__main__":
    main()
