#!/usr/bin/python3
"""The real tcrl-server under load that used to freeze or flood it:

- a heavy session (512-512 nets, batch 512, 64 updates per step) fed as fast as it takes
  transitions, while another client's hello, act and stats stay fast (p99 under 50 ms,
  none unanswered) and the heavy session's queue stays within --max-learner-lag;
- SIGTERM during that load exits within 10 s and checkpoints the heavy session;
- a client that sends requests and never reads the replies costs bounded server memory,
  and other clients are still served;
- an act request whose reply would pass --max-reply-bytes is refused with `limit`;
- a --learner sync server whose session owes 10^8 offline gradient steps still answers
  other clients, saves, and stops at SIGTERM.

Usage: check_robustness.py BIN_DIR. Prints the latency figures it measured.
"""
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

import msgpack
import zmq

HEAVY = {"hidden": [512, 512], "batch": 512, "updates_per_step": 64, "learning_starts": 512}
MAX_LAG = 64


def start_server(server_path, *flags):
    server = subprocess.Popen([server_path, "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn",
                               *flags], stdout=subprocess.PIPE, text=True)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


def stop_server(server, allowed_s):
    """SIGTERM, then SIGKILL after allowed_s; the seconds it took to exit."""
    start = time.monotonic()
    server.send_signal(signal.SIGTERM)
    try:
        server.wait(timeout=allowed_s)
    except subprocess.TimeoutExpired:
        server.kill()
        server.wait()
    return time.monotonic() - start


class Client:
    """A DEALER with one request in flight: request() returns (reply or None on timeout, seconds)."""

    def __init__(self, context, endpoint):
        self.socket = context.socket(zmq.DEALER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(endpoint)
        self.next_id = 0

    def request(self, timeout_s=5.0, stop=None, **fields):
        """stop: an Event that ends the wait early (as a timeout)."""
        self.next_id += 1
        body = {"v": 1, "id": self.next_id, **fields}
        start = time.monotonic()
        self.socket.send_multipart([b"", msgpack.packb(body, use_bin_type=True)])
        while (left := start + timeout_s - time.monotonic()) > 0 and not (stop and stop.is_set()):
            if self.socket.poll(int(1000 * min(left, 0.2))):
                reply = msgpack.unpackb(self.socket.recv_multipart()[-1], raw=False)
                if reply.get("id") == self.next_id:
                    return reply, time.monotonic() - start
        return None, time.monotonic() - start

    def close(self):
        self.socket.close()


def create(client, algo, obs_dim, action, config=None):
    reply, _ = client.request(op="create", algo=algo, obs_dim=obs_dim, action=action, seed=1, config=config or {})
    assert reply and reply["ok"], reply
    return reply["session"]


def transitions(n, t0):
    return [{"obs": [0.01 * ((t0 + i) % 7), 0.0, 0.1, -0.1], "action": (t0 + i) % 2, "reward": 1.0,
             "next_obs": [0.01 * ((t0 + i + 1) % 7), 0.0, 0.1, -0.1], "terminated": False, "truncated": False}
            for i in range(n)]


def percentile(values, q):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def measure_heavy_load(server_path, rounds=300, give_up_after=10):
    """Feeds a heavy session through one client while another times hello, act (on a light
    session) and stats (on the heavy one), then SIGTERMs the server. Returns the figures:
    latency (seconds per op), unanswered, max_pending, fed, exit_s, returncode, saved
    (checkpoints written). Stops timing after give_up_after unanswered requests."""
    context = zmq.Context()
    with tempfile.TemporaryDirectory() as state_dir:
        server, endpoint = start_server(server_path, "--state-dir", state_dir, "--max-learner-lag", str(MAX_LAG))
        feeder, watcher = Client(context, endpoint), Client(context, endpoint)
        heavy = create(feeder, "tc-dqn", 4, {"n": 2}, HEAVY)
        light = create(watcher, "tc-dqn", 4, {"n": 2})
        stop = threading.Event()
        fed = [0]

        def feed():
            while not stop.is_set():
                reply, _ = feeder.request(timeout_s=600, stop=stop, op="observe", session=heavy,
                                          transitions=transitions(100, fed[0]))
                if reply is None or not reply.get("ok"):
                    break
                fed[0] += 100

        thread = threading.Thread(target=feed, daemon=True)
        thread.start()
        while fed[0] < 600:  # past learning_starts: every transition now costs 64 big gradient steps
            time.sleep(0.05)
        latency = {"hello": [], "act": [], "stats": []}
        unanswered, max_pending = 0, 0
        for _ in range(rounds):
            for op, fields in (("hello", {}), ("act", {"session": light, "obs": [0.0, 0.1, 0.0, -0.1]}),
                               ("stats", {"session": heavy})):
                if unanswered >= give_up_after:
                    break
                reply, seconds = watcher.request(timeout_s=2.0, op=op, **fields)
                if reply is None or not reply.get("ok"):
                    unanswered += 1
                    continue
                latency[op].append(seconds)
                if op == "stats":
                    max_pending = max(max_pending, reply["stats"]["pending_transitions"])
        fed_while_timing = fed[0]
        exit_s = stop_server(server, 300)
        stop.set()
        thread.join()
        saved = sorted(f for f in os.listdir(state_dir) if f.endswith(".ckpt"))
        feeder.close()
        watcher.close()
    context.term()
    return {"latency": latency, "unanswered": unanswered, "max_pending": max_pending, "fed": fed_while_timing,
            "exit_s": exit_s, "returncode": server.returncode, "saved": saved}


def latency_line(op, values):
    if not values:
        return f"  {op:5s}: none answered"
    return (f"  {op:5s} while a heavy session trains: median {1000 * percentile(values, 0.5):.2f} ms, "
            f"p99 {1000 * percentile(values, 0.99):.2f} ms, max {1000 * max(values):.2f} ms, n={len(values)}")


def heavy_session_does_not_stall_others(bin_dir, check):
    m = measure_heavy_load(f"{bin_dir}/tcrl-server")
    latency = m["latency"]
    for op, values in latency.items():
        print(latency_line(op, values))
    print(f"  heavy session: at most {m['max_pending']} transitions queued; {m['fed']} fed")
    print(f"  SIGTERM during heavy training: exited in {m['exit_s']:.2f} s")
    check("no hello, act or stats went unanswered while a heavy session trained", m["unanswered"] == 0,
          str(m["unanswered"]))
    for op in ("hello", "act", "stats"):
        check(f"{op} p99 stays under 50 ms while a heavy session trains",
              len(latency[op]) == 300 and percentile(latency[op], 0.99) < 0.050,
              f"p99 {percentile(latency[op], 0.99):.4f} s" if latency[op] else "none answered")
    check("the heavy session was still backlogged (the load was real)", m["max_pending"] >= MAX_LAG // 2 and
          m["fed"] < 600 + 100 * 50, f"max pending {m['max_pending']}, fed {m['fed']}")
    check("the heavy session's queue stays within --max-learner-lag", m["max_pending"] <= MAX_LAG, str(m["max_pending"]))
    check("SIGTERM during heavy training exits within 10 s, cleanly", m["exit_s"] < 10 and m["returncode"] == 0,
          f"{m['exit_s']:.1f} s, rc {m['returncode']}")
    check("SIGTERM checkpoints both sessions", len(m["saved"]) == 2, str(m["saved"]))


def sync_offline_debt_blocks_nothing(bin_dir, check):
    """A --learner sync server whose session owes 10^8 offline gradient steps: other
    clients, a save and SIGTERM are served (the steps run in slices between requests)."""
    context = zmq.Context()
    with tempfile.TemporaryDirectory() as state_dir:
        server, endpoint = start_server(f"{bin_dir}/tcrl-server", "--learner", "sync", "--state-dir", state_dir)
        owner, other = Client(context, endpoint), Client(context, endpoint)
        session = create(owner, "tc-dqn", 4, {"n": 2}, {"learning_starts": 100})
        for start in range(0, 300, 100):
            reply, _ = owner.request(op="observe", session=session, transitions=transitions(100, start))
            assert reply and reply["ok"], reply
        reply, _ = owner.request(op="train_offline", session=session, gradient_steps=100_000_000)
        check("a sync server takes 10^8 offline gradient steps and answers at once", bool(reply and reply["ok"]),
              str(reply))
        answered = 0
        for op, fields in [("hello", {}), ("stats", {"session": session})] * 10:
            reply, _ = other.request(timeout_s=2.0, op=op, **fields)
            answered += bool(reply and reply["ok"])
        check("meanwhile other requests are answered within 2 s", answered == 20, f"{answered} of 20")
        saved, _ = other.request(timeout_s=10.0, op="save", session=session)
        check("and a save is written", bool(saved and saved["ok"]), str(saved))
        exit_s = stop_server(server, 30)
        check("SIGTERM stops it within 10 s, cleanly", exit_s < 10 and server.returncode == 0,
              f"{exit_s:.1f} s, rc {server.returncode}")
        owner.close()
        other.close()
    context.term()


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS:"))


def unread_replies_cost_bounded_memory(bin_dir, check):
    context = zmq.Context()
    server, endpoint = start_server(f"{bin_dir}/tcrl-server", "--max-unread-replies", "16")
    try:
        client = Client(context, endpoint)
        box = {"low": [-1.0] * 64, "high": [1.0] * 64}
        session = create(client, "ddpg", 4, box, {"actor_hidden": [16], "critic_hidden": [16]})
        batch = [[0.1, 0.2, 0.3, 0.4]] * 64  # a 64x64 action reply: about 37 KiB
        reply, _ = client.request(op="act", session=session, obs=batch)
        check("a 64-row act on a 64-dimensional box is answered", reply and reply["ok"], str(reply)[:200])
        before = rss_kib(server.pid)
        # A peer that never reads: it sends 2000 requests (about 74 MB of replies).
        hog = context.socket(zmq.DEALER)
        hog.setsockopt(zmq.RCVHWM, 1)
        hog.setsockopt(zmq.RCVBUF, 4096)
        hog.setsockopt(zmq.LINGER, 0)
        hog.connect(endpoint)
        packed = msgpack.packb({"v": 1, "op": "act", "session": session, "obs": batch})
        marker = create(client, "dqn", 1, {"n": 2}, {"hidden": [4], "replay_capacity": 100})
        for _ in range(2000):
            hog.send_multipart([b"", packed])
        # Each peer's requests are served in order (those beyond 16 waiting are refused
        # `limit`): once a close from the hog has taken effect, every act before it has been
        # answered or refused. It is sent again until one is not refused.
        close = [b"", msgpack.packb({"v": 1, "op": "close", "session": marker})]
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                hog.send_multipart(close, flags=zmq.NOBLOCK)
            except zmq.Again:
                pass
            reply, seconds = client.request(timeout_s=30, op="list")
            if reply is None or marker not in [s["session"] for s in reply["sessions"]]:
                break
        grown_mib = (rss_kib(server.pid) - before) / 1024
        print(f"  2000 unread 37 KiB act replies grew the server by {grown_mib:.1f} MiB "
              f"(--max-unread-replies 16); list meanwhile in {1000 * seconds:.1f} ms")
        check("another client is answered while one does not read", reply is not None and reply["ok"])
        check("the flooding client's close took effect within 60 s",
              reply is not None and marker not in [s["session"] for s in reply["sessions"]])
        check("a client that never reads grows the server by less than 24 MiB", grown_mib < 24, f"{grown_mib:.1f} MiB")
        hog.close()
        client.close()
    finally:
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=10)
    context.term()


def oversize_reply_is_refused(bin_dir, check):
    context = zmq.Context()
    server, endpoint = start_server(f"{bin_dir}/tcrl-server", "--max-reply-bytes", "100000")
    try:
        client = Client(context, endpoint)
        hello, _ = client.request(op="hello")
        check("hello states the reply limit", hello["limits"].get("max_reply_bytes") == 100000, str(hello["limits"]))
        box = {"low": [-1.0] * 4096, "high": [1.0] * 4096}
        session = create(client, "ddpg", 1, box, {"actor_hidden": [8], "critic_hidden": [8], "replay_capacity": 100})
        reply, _ = client.request(op="act", session=session, obs=[[0.5]] * 8)
        error = (reply or {}).get("error", {})
        check("an act whose reply would pass --max-reply-bytes gets limit", error.get("code") == "limit"
              and "--max-reply-bytes" in error.get("message", ""), str(reply)[:300])
        reply, _ = client.request(op="act", session=session, obs=[0.5])
        check("one row of the same session still fits and is answered", reply and reply["ok"]
              and len(reply["action"]) == 4096)
        client.close()
    finally:
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=10)
    context.term()


def main():
    bin_dir = sys.argv[1]
    failed = []

    def check(name, ok, detail=""):
        print(("ok   " if ok else "FAIL ") + name + ("" if ok or not detail else f": {detail}"))
        if not ok:
            failed.append(name)

    heavy_session_does_not_stall_others(bin_dir, check)
    unread_replies_cost_bounded_memory(bin_dir, check)
    oversize_reply_is_refused(bin_dir, check)
    sync_offline_debt_blocks_nothing(bin_dir, check)
    print(f"{len(failed)} failed" if failed else "all passed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
