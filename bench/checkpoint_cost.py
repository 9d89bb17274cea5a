#!/usr/bin/python3
"""What one session's checkpoint costs: the file, the time to save it, the server's peak
resident memory while it saves and while it restores, how long another client's requests
wait meanwhile (p50, p99 and the slowest, against the same client's before the save), and
how long a restarted server takes to answer and to restore.

    bench/checkpoint_cost.py build/bin/tcrl-server [--transitions 100000] [--capacity 1000000] [--probe hello|act]

The session is a DQN with 64 observations and the given replay capacity, filled with that
many random transitions through observe. Memory is read from /proc (VmRSS before, VmHWM
after: the high-water mark). Run it for two builds side by side to compare them.
"""
import argparse
import json
import os
import signal
import subprocess
import tempfile
import threading
import time

import msgpack
import numpy as np
import zmq

OBS_DIM = 64


def start(server_path, state_dir):
    server = subprocess.Popen([server_path, "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn",
                               "--state-dir", state_dir, "--max-session-mb", "100000", "--max-total-mb", "100000",
                               "--max-message-bytes", str(64 << 20)], stdout=subprocess.PIPE, text=True)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


def mib(pid, field):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


class Client:
    def __init__(self, context, endpoint):
        self.socket = context.socket(zmq.DEALER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(endpoint)
        self.next_id = 0

    def call(self, timeout=600, **fields):
        self.next_id += 1
        self.socket.send_multipart([b"", msgpack.packb({"v": 1, "id": self.next_id, **fields}, use_bin_type=True)])
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.socket.poll(100):
                reply = msgpack.unpackb(self.socket.recv_multipart()[-1], raw=False)
                if reply.get("id") == self.next_id:
                    return reply
        raise TimeoutError(fields.get("op"))


def probe_latencies(context, endpoint, request, stop, out):
    """Another client's request (hello, or act on a small session), one every 2 ms until
    stop: (when it was sent, how long its reply took) each."""
    client = Client(context, endpoint)
    while not stop.is_set():
        start = time.monotonic()
        assert client.call(**request)["ok"]
        out.append((start, time.monotonic() - start))
        time.sleep(0.002)


def percentiles_ms(waits):
    """p50, p99 and the slowest of a list of seconds, in ms."""
    ordered = sorted(waits)
    pick = lambda q: ordered[min(len(ordered) - 1, int(q * len(ordered)))]  # noqa: E731
    return {"p50_ms": round(1000 * pick(0.5), 2), "p99_ms": round(1000 * pick(0.99), 2),
            "max_ms": round(1000 * ordered[-1], 2), "n": len(ordered)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("server")
    parser.add_argument("--transitions", type=int, default=100000)
    parser.add_argument("--capacity", type=int, default=1000000)
    parser.add_argument("--probe", choices=["hello", "act"], default="hello",
                        help="what the other client sends: hello, or act on a small DQN session of its own")
    parser.add_argument("--idle-seconds", type=float, default=3.0,
                        help="how long the probe runs before each save, for its idle latencies")
    parser.add_argument("--saves", type=int, default=1, help="saves, each after an idle stretch")
    args = parser.parse_args()
    context = zmq.Context()
    rng = np.random.default_rng(1)
    result = {"server": args.server, "transitions": args.transitions, "capacity": args.capacity}
    with tempfile.TemporaryDirectory() as state_dir:
        server, endpoint = start(args.server, state_dir)
        client = Client(context, endpoint)
        session = client.call(op="create", algo="dqn", obs_dim=OBS_DIM, action={"n": 2}, seed=1,
                              config={"replay_capacity": args.capacity, "learning_starts": 10 ** 9})["session"]
        for first in range(0, args.transitions, 2048):
            rows = rng.uniform(-1, 1, size=(min(2048, args.transitions - first), OBS_DIM)).tolist()
            batch = [{"obs": obs, "action": (first + i) % 2, "reward": 0.5, "next_obs": obs} for i, obs in enumerate(rows)]
            assert client.call(op="observe", session=session, transitions=batch)["ok"]
        result["rss_before_save_mib"] = round(mib(server.pid, "VmRSS"))
        request = {"op": "hello"}
        if args.probe == "act":
            small = client.call(op="create", algo="dqn", obs_dim=OBS_DIM, action={"n": 2}, seed=2)["session"]
            request = {"op": "act", "session": small, "obs": [0.1] * OBS_DIM}
        stop, waits = threading.Event(), []
        watcher = threading.Thread(target=probe_latencies, args=(context, endpoint, request, stop, waits))
        watcher.start()
        idle_windows, save_windows = [], []
        for _ in range(args.saves):
            start_idle = time.monotonic()
            time.sleep(args.idle_seconds)
            start_save = time.monotonic()
            saved = client.call(op="save", session=session)
            save_windows.append((start_save, time.monotonic()))
            idle_windows.append((start_idle + 0.2, start_save))
            assert saved["ok"], saved
        time.sleep(0.2)
        stop.set()
        watcher.join()
        result["save_s"] = [round(b - a, 2) for a, b in save_windows]
        result["peak_rss_save_mib"] = round(mib(server.pid, "VmHWM"))

        def within(windows):
            return [w for t, w in waits if any(a <= t < b for a, b in windows)]
        idle = percentiles_ms(within(idle_windows))
        during = percentiles_ms(within(save_windows))
        result[f"{args.probe}_idle"] = idle
        result[f"{args.probe}_during_save"] = during
        result["p99_during_over_idle"] = round(during["p99_ms"] / idle["p99_ms"], 2)
        result["file_mib"] = round(os.path.getsize(saved["path"]) / 2 ** 20, 1)
        server.send_signal(signal.SIGKILL)
        server.wait()

        start_restore = time.monotonic()
        server, endpoint = start(args.server, state_dir)
        client = Client(context, endpoint)
        client.call(op="hello")
        result["first_reply_after_start_s"] = round(time.monotonic() - start_restore, 2)
        while True:
            reply = client.call(op="stats", session=session)
            if reply.get("ok"):
                break
            time.sleep(0.05)
        result["restored_after_start_s"] = round(time.monotonic() - start_restore, 2)
        result["peak_rss_restore_mib"] = round(mib(server.pid, "VmHWM"))
        server.send_signal(signal.SIGKILL)
        server.wait()
    print(json.dumps(result))


if __name__ == "__main__":
    main()
