#!/usr/bin/python3
"""What one session's checkpoint costs: the file, the time to save it, the server's peak
resident memory while it saves and while it restores, how long other clients wait
meanwhile, and how long a restarted server takes to answer and to restore.

    bench/checkpoint_cost.py build/bin/tcrl-server [--transitions 100000] [--capacity 1000000]

The session is a DQN with 64 observations and the given replay capacity, filled with that
many random transitions through observe. Memory is read from /proc (VmRSS before, VmHWM
after: the high-water mark). Run it for two builds side by side to compare them.
"""
import argparse
import json
import os
import random
import signal
import subprocess
import tempfile
import threading
import time

import msgpack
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


def hello_latencies(context, endpoint, stop, out):
    """Another client's hello, one after the other, until stop: the slowest wait."""
    client = Client(context, endpoint)
    while not stop.is_set():
        start = time.monotonic()
        client.call(op="hello")
        out.append(time.monotonic() - start)
        time.sleep(0.01)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("server")
    parser.add_argument("--transitions", type=int, default=100000)
    parser.add_argument("--capacity", type=int, default=1000000)
    args = parser.parse_args()
    context = zmq.Context()
    rng = random.Random(1)
    result = {"server": args.server, "transitions": args.transitions, "capacity": args.capacity}
    with tempfile.TemporaryDirectory() as state_dir:
        server, endpoint = start(args.server, state_dir)
        client = Client(context, endpoint)
        session = client.call(op="create", algo="dqn", obs_dim=OBS_DIM, action={"n": 2}, seed=1,
                              config={"replay_capacity": args.capacity, "learning_starts": 10 ** 9})["session"]
        batch = []
        for t in range(args.transitions):
            obs = [rng.uniform(-1, 1) for _ in range(OBS_DIM)]
            batch.append({"obs": obs, "action": t % 2, "reward": 0.5, "next_obs": obs})
            if len(batch) == 2048 or t == args.transitions - 1:
                assert client.call(op="observe", session=session, transitions=batch)["ok"]
                batch = []
        result["rss_before_save_mib"] = round(mib(server.pid, "VmRSS"))
        stop, waits = threading.Event(), []
        watcher = threading.Thread(target=hello_latencies, args=(context, endpoint, stop, waits))
        watcher.start()
        time.sleep(0.2)
        start_save = time.monotonic()
        saved = client.call(op="save", session=session)
        result["save_s"] = round(time.monotonic() - start_save, 2)
        time.sleep(0.2)
        stop.set()
        watcher.join()
        assert saved["ok"], saved
        result["peak_rss_save_mib"] = round(mib(server.pid, "VmHWM"))
        result["slowest_hello_during_save_ms"] = round(1000 * max(waits), 1)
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
