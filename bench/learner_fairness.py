#!/usr/bin/python3
"""A light plant session's step latency and update ratio while a heavy session trains, for
several tcrl-server builds in alternating runs.

    bench/learner_fairness.py [--repeats 3] [--seconds 10] before=/tmp/before/tcrl-server now=build/bin/tcrl-server

Each run starts a fresh server (plaintext, loopback, async learner, its default threads)
with, in turn:
- alone: the light session only;
- offline: a heavy session (tc-dqn, 1024-1024 nets, batch 1024: tens of GFLOP a gradient
  step) that imported 1 100 transitions of history and owes 10^6 offline gradient steps;
- online: the same heavy session fed by its own client, one step after another, as fast as
  its learner takes them.
The light session (tc-hybrid, 9 observations, 4 choices and 2 valves, the building preset,
learning from step 100) is stepped by one client at 50 Hz for --seconds. Prints per run the
light client's step p50, p99 and max, the steps it got through, and its update ratio: the
gradient steps its learner had taken, the steps still owed and the transitions still queued
when the client stopped, and "kept", the share of the gradient steps its env steps owe that
its learner had run (1.0: the ratio held, nothing lags); then the medians per build and
scenario.
"""
import argparse
import statistics
import subprocess
import threading
import time

import msgpack
import zmq

LIGHT = {"algo": "tc-hybrid", "obs_dim": 9, "action": {"n": 4, "low": [-1.0, -1.0], "high": [1.0, 1.0]},
         "preset": "building-15min", "config": {"dqn_learning_starts": 100, "ddpg_learning_starts": 100}}
HEAVY = {"algo": "tc-dqn", "obs_dim": 9, "action": {"n": 4},
         "config": {"hidden": [1024, 1024], "batch": 1024, "learning_starts": 1024}}
PERIOD_S = 0.02  # 50 Hz


def call(socket, body, timeout_ms=120_000):
    socket.send_multipart([b"", msgpack.packb({"v": 1, **body}, use_bin_type=True)])
    if not socket.poll(timeout_ms):
        raise TimeoutError(f"no reply to {body['op']} in {timeout_ms} ms")
    reply = msgpack.unpackb(socket.recv_multipart()[-1], raw=False)
    if not reply.get("ok"):
        raise RuntimeError(f"{body['op']}: {reply.get('error')}")
    return reply


def obs(t):
    return [0.1 * ((t + i) % 10) for i in range(9)]


def connect(context, endpoint):
    s = context.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.connect(endpoint)
    return s


def heavy_session(socket, scenario):
    session = call(socket, {"op": "create", **HEAVY})["session"]
    history = [{"obs": obs(t), "action": t % 4, "reward": 0.1, "next_obs": obs(t + 1)} for t in range(1100)]
    for start in range(0, len(history), 100):
        call(socket, {"op": "observe", "session": session, "transitions": history[start:start + 100]})
    if scenario == "offline":
        call(socket, {"op": "train_offline", "session": session, "gradient_steps": 1_000_000})
    return session


def feed_heavy(context, endpoint, session, stop):
    """One step after another on the heavy session: each waits for its learner."""
    s = connect(context, endpoint)
    call(s, {"op": "step", "session": session, "actor": "heavy", "obs": obs(0), "reset": True})
    t = 1
    while not stop.is_set():
        try:
            call(s, {"op": "step", "session": session, "actor": "heavy", "obs": obs(t), "reward": 0.1}, 5_000)
        except TimeoutError:
            continue
        t += 1
    s.close()


def light_run(context, endpoint, seconds):
    s = connect(context, endpoint)
    session = call(s, {"op": "create", **LIGHT})["session"]
    latencies = []
    next_tick = time.monotonic()
    end = next_tick + seconds
    t = 0
    while time.monotonic() < end:
        body = {"op": "step", "session": session, "actor": "plant", "obs": obs(t)}
        body.update({"reset": True} if t % 100 == 0 else {"reward": -0.5})
        start = time.monotonic()
        call(s, body, 60_000)
        latencies.append(time.monotonic() - start)
        t += 1
        next_tick += PERIOD_S
        time.sleep(max(0.0, next_tick - time.monotonic()))
    stats = call(s, {"op": "stats", "session": session, "last_episodes": 0})["stats"]
    s.close()
    return latencies, t, stats


def run_once(server_path, scenario, seconds):
    server = subprocess.Popen([server_path, "--endpoint", "tcp://127.0.0.1:*", "--log-level", "error"],
                              stdout=subprocess.PIPE, text=True)
    endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
    context = zmq.Context()
    stop = threading.Event()
    feeder = None
    try:
        if scenario != "alone":
            control = connect(context, endpoint)
            heavy = heavy_session(control, scenario)
            if scenario == "online":
                feeder = threading.Thread(target=feed_heavy, args=(context, endpoint, heavy, stop))
                feeder.start()
            time.sleep(1.0)  # the heavy session is training before the light one starts
        latencies, steps, stats = light_run(context, endpoint, seconds)
    finally:
        stop.set()
        if feeder is not None:
            feeder.join()
        server.terminate()
        server.wait(timeout=60)
        context.destroy(linger=0)
    ordered = sorted(latencies)
    return {"p50_ms": 1e3 * ordered[len(ordered) // 2], "p99_ms": 1e3 * ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))],
            "max_ms": 1e3 * ordered[-1], "steps": steps, "wanted": int(seconds / PERIOD_S),
            "env_steps": stats["env_steps"], "gradient_steps": stats["gradient_steps"],
            "owed": stats["gradient_steps_owed"], "pending": stats["pending_transitions"],
            # the share of what its env steps owe (each head one step per env step from the 100th,
            # the first with a whole batch of either head) that its learner had run when the client stopped
            "kept": stats["gradient_steps"] / max(1, 2 * (stats["env_steps"] - 99))}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("builds", nargs="+", help="NAME=PATH of a tcrl-server")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--scenarios", default="alone,offline,online")
    args = parser.parse_args()
    builds = [b.split("=", 1) for b in args.builds]
    results = {}
    for repeat in range(args.repeats):
        for scenario in args.scenarios.split(","):
            for name, path in builds:
                r = run_once(path, scenario, args.seconds)
                results.setdefault((name, scenario), []).append(r)
                print(f"run {repeat + 1} {name:>8} {scenario:>7}: step p50 {r['p50_ms']:.2f} ms, p99 {r['p99_ms']:.2f} ms, "
                      f"max {r['max_ms']:.0f} ms; {r['steps']}/{r['wanted']} steps; {r['gradient_steps']} gradient steps "
                      f"for {r['env_steps']} env steps, {r['owed']} owed and {r['pending']} queued at the end "
                      f"(kept {r['kept']:.3f})", flush=True)
    print("\nmedians over runs:")
    for (name, scenario), rs in results.items():
        med = {k: statistics.median(r[k] for r in rs) for k in ("p50_ms", "p99_ms", "max_ms", "steps", "kept")}
        print(f"{name:>8} {scenario:>7}: step p50 {med['p50_ms']:.2f} ms, p99 {med['p99_ms']:.2f} ms, max {med['max_ms']:.0f} ms, "
              f"{med['steps']:.0f} steps, kept {med['kept']:.3f}")


if __name__ == "__main__":
    main()
