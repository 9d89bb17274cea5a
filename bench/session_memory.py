#!/usr/bin/python3
"""Resident memory a session costs a tcrl-server: the server's VmRSS before and after
creating one session of each algorithm with its default config (cart-pole's sizes for the
discrete ones, pendulum's for the box ones, the cooling plant's for the hybrid ones), and
after filling its replay buffer to capacity through observe (learning held off, so only
memory is measured); then one DQN session of 1 000 000 transitions.

    bench/session_memory.py build/bin/tcrl-server [--big 1000000] [--planners build/bin]

With --planners, also an mpc session of each bundled plant (its client's building-15min
preset) after 300 steps, past its identification, so its plans have run: an mpc session
keeps no replay, so that is its size for good.

Each session is measured in a server of its own. Prints one JSON line per session: MiB it
added when created and when full, the transitions it held, and the server's whole VmRSS.
"""
import argparse
import json
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 2)[0] + "/clients/python")
import tcrl  # noqa: E402

SESSIONS = [  # algo, obs_dim, action space
    ("dqn", 4, {"n": 2}), ("tc-dqn", 4, {"n": 2}),
    ("ddpg", 3, {"low": [-2.0], "high": [2.0]}), ("tc-ddpg", 3, {"low": [-2.0], "high": [2.0]}),
    ("tc-hybrid", 8, {"n": 5, "low": [0.0, 0.0], "high": [1.0, 1.0]}),
]


def rss_mib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS")


def action_of(space, rng, n):
    if "n" in space and "low" in space:
        return [{"discrete": int(rng.integers(space["n"])), "continuous": [0.5] * len(space["low"])} for _ in range(n)]
    if "n" in space:
        return [int(a) for a in rng.integers(space["n"], size=n)]
    return [[0.0] * len(space["low"]) for _ in range(n)]


def fill(session, obs_dim, space, transitions):
    rng = np.random.default_rng(1)
    for first in range(0, transitions, 4096):
        n = min(4096, transitions - first)
        obs = rng.uniform(-1, 1, size=(n + 1, obs_dim))
        actions = action_of(space, rng, n)
        session.observe([{"obs": obs[i], "action": actions[i], "reward": 0.0, "next_obs": obs[i + 1]} for i in range(n)])


def measure(client, pid, algo, obs_dim, space, config):
    """The session's memory when created and once every replay buffer it has is full."""
    before = rss_mib(pid)
    session = client.create_session(algo, obs_dim, space, config=config)
    created = rss_mib(pid)
    settings = session.stats(last_episodes=0)["config"]
    capacity = max(int(v) for k, v in settings.items() if k.endswith("replay_capacity"))
    fill(session, obs_dim, space, capacity)
    full = rss_mib(pid)
    stats = session.stats(last_episodes=0)
    return {"algo": algo, "obs_dim": obs_dim, "config": config, "replay_size": stats["replay_size"],
            "created_mib": round(created - before, 1), "full_mib": round(full - before, 1)}


def planning_session(server_path, bin_dir, plant):
    """A plant's mpc session after 300 steps through its own client, in a server of its own."""
    server = subprocess.Popen([server_path, "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn"],
                              stdout=subprocess.PIPE, text=True)
    endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
    try:
        time.sleep(0.2)
        before = rss_mib(server.pid)
        subprocess.run([f"{bin_dir}/tcrl-{plant}", "--endpoint", endpoint, "--algo", "mpc", "--preset",
                        "building-15min", "--steps", "300", "--eval-episodes", "0", "--quiet"],
                       stdout=subprocess.DEVNULL, check=True)
        with tcrl.Client(endpoint, timeout=30) as client:
            (listed,) = client.list()
            stats = client.session(listed["session"]).stats(last_episodes=0)
        return {"algo": "mpc", "plant": plant, "obs_dim": listed["obs_dim"], "acts": stats["act_ms"]["acts"],
                "planned_mib": round(rss_mib(server.pid) - before, 1), "server_mib": round(rss_mib(server.pid), 1)}
    finally:
        server.terminate()
        server.wait()


def one_session(server_path, algo, obs_dim, space, config):
    """measure() in a server of its own, so no other session's freed memory is reused."""
    server = subprocess.Popen([server_path, "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn",
                               "--learner", "sync", "--max-session-mb", "100000", "--max-total-mb", "100000",
                               "--max-message-bytes", str(64 << 20)], stdout=subprocess.PIPE, text=True)
    endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
    try:
        with tcrl.Client(endpoint, timeout=120) as client:
            result = measure(client, server.pid, algo, obs_dim, space, config)
            result["server_mib"] = round(rss_mib(server.pid), 1)
            return result
    finally:
        server.terminate()
        server.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("server")
    parser.add_argument("--big", type=int, default=1_000_000)
    parser.add_argument("--planners", metavar="BIN_DIR", help="also the plants' mpc sessions, through tcrl-cooling "
                        "and tcrl-heating from BIN_DIR")
    args = parser.parse_args()
    if args.planners:
        for plant in ("cooling", "heating"):
            print(json.dumps(planning_session(args.server, args.planners, plant)), flush=True)
    for algo, obs_dim, space in SESSIONS:  # the default config, learning held off
        hybrid = "n" in space and "low" in space
        hold = {"dqn_learning_starts": 10**9, "ddpg_learning_starts": 10**9} if hybrid else {"learning_starts": 10**9}
        print(json.dumps(one_session(args.server, algo, obs_dim, space, hold)), flush=True)
    big = {"learning_starts": 10**9, "replay_capacity": args.big}
    print(json.dumps(one_session(args.server, "dqn", 4, {"n": 2}, big)), flush=True)


if __name__ == "__main__":
    main()
