#!/usr/bin/python3
"""Aggregate gradient steps per second of S busy sessions with T learner threads: one
tcrl-server per (S, T), each session fed by a client that keeps its learner queue full
(updates_per_step 4, so the learner, not the client, sets the pace). The thread counts
alternate within each round, so every configuration sees the same machine.

    bench/learner_threads.py build/bin [--sessions 1 2 4 8] [--threads 1 2] [--rounds 3] [--seconds 5]

Prints one JSON line per (sessions, threads) with the median over rounds of the aggregate
gradient steps per second, then, per session count, each thread count's ratio to the
first (the speed-up).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import threading
import time

import numpy as np

PACKAGE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "clients", "python")
sys.path.insert(0, PACKAGE)
import tcrl  # noqa: E402

CONFIG = {"learning_starts": 200, "updates_per_step": 4, "replay_capacity": 20000}


def start(bin_dir, threads):
    server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn",
                               "--learner-threads", str(threads)], stdout=subprocess.PIPE, text=True)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


def feed(endpoint, session_id, stop):
    """Observes batches of 16 pendulum-sized transitions until stop is set; each batch is
    answered once the session's learner queue has room, so the queue stays full."""
    rng = np.random.default_rng(abs(hash(session_id)) % 2**32)
    with tcrl.Client(endpoint, timeout=30) as client:
        session = client.session(session_id)
        while not stop.is_set():
            obs = rng.uniform(-1, 1, size=(17, 3))
            session.observe([{"obs": obs[i], "action": rng.uniform(-2, 2, size=1), "reward": float(-obs[i, 0] ** 2),
                              "next_obs": obs[i + 1]} for i in range(16)])


def measure(bin_dir, algo, sessions, threads, seconds):
    """Aggregate gradient steps per second over `seconds`, after the sessions are learning."""
    server, endpoint = start(bin_dir, threads)
    stop = threading.Event()
    feeders = []
    try:
        with tcrl.Client(endpoint, timeout=30) as client:
            space = {"n": 3} if "dqn" in algo else {"low": [-2.0], "high": [2.0]}
            ids = [client.create_session(algo, 3, space, config=CONFIG, seed=s).id for s in range(sessions)]
            feeders = [threading.Thread(target=feed, args=(endpoint, i, stop)) for i in ids]
            for f in feeders:
                f.start()

            def total():
                return sum(client.session(i).stats(last_episodes=0)["gradient_steps"] for i in ids)
            deadline = time.monotonic() + 60
            while any(client.session(i).stats(last_episodes=0)["gradient_steps"] == 0 for i in ids):
                if time.monotonic() > deadline:
                    raise RuntimeError("the sessions did not start learning within 60 s")
                time.sleep(0.1)
            time.sleep(1.0)  # past the first turns
            t0, g0 = time.monotonic(), total()
            time.sleep(seconds)
            t1, g1 = time.monotonic(), total()
        return (g1 - g0) / (t1 - t0)
    finally:
        stop.set()
        for f in feeders:
            f.join()
        server.terminate()
        server.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bin_dir")
    parser.add_argument("--algo", default="tc-ddpg")
    parser.add_argument("--sessions", type=int, nargs="+", default=[1, 2, 4, 8])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    for sessions in args.sessions:
        rates = {t: [] for t in args.threads}
        for r in range(args.rounds):
            for threads in args.threads:
                rates[threads].append(measure(args.bin_dir, args.algo, sessions, threads, args.seconds))
                print(f"{sessions} sessions, {threads} threads, round {r + 1}/{args.rounds}: "
                      f"{rates[threads][-1]:.0f} gradient steps/s", file=sys.stderr)
        medians = {t: statistics.median(v) for t, v in rates.items()}
        for t, m in medians.items():
            print(json.dumps({"algo": args.algo, "sessions": sessions, "learner_threads": t,
                              "gradient_steps_per_s": round(m), "runs": [round(v) for v in rates[t]]}))
        base = args.threads[0]
        print(json.dumps({"algo": args.algo, "sessions": sessions, "speedup_over_threads": base,
                          "ratios": {t: round(medians[t] / medians[base], 3) for t in args.threads}}))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
