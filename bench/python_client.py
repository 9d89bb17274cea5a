#!/usr/bin/python3
"""What the Python package costs over the wire: act and step latency through tcrl.Session
against the same requests sent pre-encoded on a bare pyzmq DEALER (the floor for any
Python client), and cart-pole training rate from Python against the C++ tcrl-cartpole.
Rounds alternate between the two sides so machine noise hits both; medians are reported.

Usage: bench/python_client.py [--bin-dir build/bin] [--rounds 5] [--seconds 1] [--train-steps 10000]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import msgpack
import numpy as np
import zmq

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = os.path.join(HERE, "..", "clients", "python")
sys.path[:0] = [PACKAGE, os.path.join(PACKAGE, "examples")]
import tcrl  # noqa: E402
from cartpole import CartPole  # noqa: E402


def start_server(bin_dir):
    server = subprocess.Popen([os.path.join(bin_dir, "tcrl-server"), "--endpoint", "tcp://127.0.0.1:*",
                               "--log-level", "warn"], stdout=subprocess.PIPE, text=True)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


def latencies_us(call, seconds):
    out = []
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        t = time.perf_counter()
        call()
        out.append((time.perf_counter() - t) * 1e6)
    return out


def raw_caller(endpoint, body):
    sock = zmq.Context.instance().socket(zmq.DEALER)
    sock.setsockopt(zmq.LINGER, 0)
    sock.connect(endpoint)

    def call():
        sock.send_multipart([b"", body])
        reply = msgpack.unpackb(sock.recv_multipart()[-1], raw=False)
        assert reply["ok"], reply
    return call


def compare_latency(name, package_call, raw_call, rounds, seconds):
    package, raw = [], []
    for _ in range(rounds):
        package.append(statistics.median(latencies_us(package_call, seconds)))
        raw.append(statistics.median(latencies_us(raw_call, seconds)))
    p, r = statistics.median(package), statistics.median(raw)
    print(json.dumps({"op": name, "package_p50_us": round(p, 1), "raw_pyzmq_p50_us": round(r, 1),
                      "ratio": round(p / r, 2), "rounds": rounds}))


def python_train_rate(endpoint, steps, seed):
    with tcrl.Client(endpoint) as client:
        session = client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=seed)
        result = tcrl.train(session, CartPole(), steps=steps, seed=seed, progress=False)
        session.close()
    return result.steps / result.wall_s


def cpp_train_rate(bin_dir, endpoint, steps, seed):
    run = subprocess.run([os.path.join(bin_dir, "tcrl-cartpole"), "--endpoint", endpoint, "--seed", str(seed),
                          "--steps", str(steps), "--eval-episodes", "0", "--json", "--quiet"],
                         capture_output=True, text=True, check=True)
    summary = json.loads(run.stdout.strip().splitlines()[-1])["summary"]
    return summary["steps"] / summary["wall_s"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bin-dir", default=os.path.join(HERE, "..", "build", "bin"))
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--train-steps", type=int, default=10_000)
    args = parser.parse_args()
    server, endpoint = start_server(args.bin_dir)
    try:
        with tcrl.Client(endpoint) as client:
            session = client.create_session(algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=1)
            obs = np.array([0.01, -0.5, 0.25, 1.5], dtype=np.float32)
            act_body = msgpack.packb({"v": 1, "op": "act", "id": 1, "session": session.id, "obs": obs.tobytes(),
                                      "explore": True})
            compare_latency("act", lambda: session.act(obs), raw_caller(endpoint, act_body), args.rounds, args.seconds)
            session.step(obs, actor="package", reset=True)
            raw_step = raw_caller(endpoint, msgpack.packb({"v": 1, "op": "step", "id": 1, "session": session.id,
                                                          "actor": "raw", "obs": obs.tobytes(), "reward": 1.0}))
            compare_latency("step", lambda: session.step(obs, reward=1.0, actor="package"), raw_step, args.rounds,
                            args.seconds)
            session.close()
        python, cpp = [], []
        for seed in range(1, args.rounds + 1):
            python.append(python_train_rate(endpoint, args.train_steps, seed))
            cpp.append(cpp_train_rate(args.bin_dir, endpoint, args.train_steps, seed))
        p, c = statistics.median(python), statistics.median(cpp)
        print(json.dumps({"op": "cart-pole training", "steps": args.train_steps, "python_steps_per_s": round(p),
                          "cpp_steps_per_s": round(c), "ratio": round(p / c, 2), "seeds": args.rounds}))
    finally:
        server.terminate()
        server.wait(timeout=20)


if __name__ == "__main__":
    main()
