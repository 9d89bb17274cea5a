#!/usr/bin/python3
"""The real tcrl-server killed with SIGKILL, never asked to save:

- killed while it trains a session with --checkpoint-every 0.5: restarted on the same
  state dir, the session is back with at least the env steps of the last periodic
  checkpoint it reported, and it learns on;
- killed again and again in the middle of a checkpoint write (while a session trains and
  is checkpointed every 0.05 s, the kill comes as soon as its temporary file appears, and
  the file is still there after the kill): each restart brings the session back from a
  good checkpoint, no temporary file survives the restart, and the env steps never go
  backwards;
- SIGTERM when a session cannot be saved exits non-zero;
- killed in the middle of a `tcrl import` of a plant's history: the importer goes on from
  what the restarted session holds, and the session ends with every row once.

Usage: check_durability.py BIN_DIR.
"""
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

import msgpack
import zmq


SERVERS = []  # every server started, killed at the end whatever happened


def start_server(server_path, state_dir, *flags, endpoint="tcp://127.0.0.1:*"):
    server = subprocess.Popen([server_path, "--endpoint", endpoint, "--log-level", "warn",
                               "--state-dir", state_dir, *flags], stdout=subprocess.PIPE, text=True)
    SERVERS.append(server)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


class Client:
    """call() asks again, as the bundled clients do, while the server answers unavailable
    with a retry hint (a session it is still restoring); call_once() does not."""

    def __init__(self, context, endpoint):
        self.socket = context.socket(zmq.DEALER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(endpoint)
        self.next_id = 0

    def call_once(self, **fields):
        self.next_id += 1
        self.socket.send_multipart([b"", msgpack.packb({"v": 1, "id": self.next_id, **fields}, use_bin_type=True)])
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            if self.socket.poll(200):
                reply = msgpack.unpackb(self.socket.recv_multipart()[-1], raw=False)
                if reply.get("id") == self.next_id:
                    return reply
        raise TimeoutError(f"no reply to {fields.get('op')}")

    def call(self, **fields):
        deadline = time.monotonic() + 60
        while True:
            reply = self.call_once(**fields)
            error = reply.get("error") or {}
            if error.get("code") != "unavailable" or "retry_after_ms" not in error or time.monotonic() > deadline:
                return reply
            time.sleep(error["retry_after_ms"] / 1000.0)

    def close(self):
        self.socket.close()


def stats(client, session):
    return client.call(op="stats", session=session)["stats"]


def train(client, session, steps, rng, obs_dim, until=None):
    """steps env steps in episodes of 50, or fewer: it stops as soon as until() is true.
    Returns whether until() stopped it."""
    client.call(op="step", session=session, obs=[0.0] * obs_dim, reset=True)
    for t in range(steps):
        obs = [rng.uniform(-1, 1) for _ in range(obs_dim)]
        reply = client.call(op="step", session=session, obs=obs, reward=rng.uniform(-1, 1), terminated=(t % 50 == 49))
        assert reply["ok"], reply
        if until is not None and until():
            return True
        if t % 50 == 49:
            client.call(op="step", session=session, obs=obs, reset=True)
    return False


def kill(server):
    server.send_signal(signal.SIGKILL)
    server.wait(timeout=10)


HISTORY_MAP = """time = "time"
step = 900
observation = ["T_zone", "price"]
reward = "-(cost + 4*max(0, T_zone - 24))"
[action]
discrete = { column = "setpoint", values = [0.95, 1.0, 1.05] }
"""


def import_killed_midway(server_path, check, context, rows=300000):
    """A server killed with SIGKILL while `tcrl import` sends it a plant's history: the
    importer retries, is told where the restarted session stands, and goes on from there. The
    log is long enough (seconds of import on a fast machine) that a periodic checkpoint comes
    while it runs."""
    python_package = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "clients", "python")
    with tempfile.TemporaryDirectory() as work:
        state_dir = os.path.join(work, "state")
        log, plan = os.path.join(work, "trend.csv"), os.path.join(work, "map.toml")
        with open(log, "w") as f:
            f.write("time,T_zone,price,setpoint,cost\n")
            for t in range(rows):
                f.write(f"{900 * t},{22 + (t % 40) * 0.1:.1f},0.2,{[0.95, 1.0, 1.05][t % 3]},{0.3 + (t % 7) * 0.01:.2f}\n")
        with open(plan, "w") as f:
            f.write(HISTORY_MAP)
        server, endpoint = start_server(server_path, state_dir, "--checkpoint-every", "0.5")
        client = Client(context, endpoint)
        session = client.call(op="create", algo="dqn", obs_dim=2, action={"n": 3}, seed=6,
                              config={"learning_starts": 1000000})["session"]
        importer = subprocess.Popen([sys.executable, "-m", "tcrl", "--endpoint", endpoint, "--timeout", "1",
                                     "--retries", "120", "import", session, log, "--map", plan, "--batch", "200"],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    env={**os.environ, "PYTHONPATH": python_package})
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and stats(client, session)["checkpoint"].get("env_steps", 0) <= 0:
            time.sleep(0.01)
        checkpointed = stats(client, session)["checkpoint"]["env_steps"]
        while time.monotonic() < deadline and stats(client, session)["env_steps"] < checkpointed + 2000:
            time.sleep(0.01)
        sent = stats(client, session)["env_steps"]
        kill(server)  # the rows sent since the periodic checkpoint, 2000 and more, are lost with it
        check("the server was killed in the middle of the import, past its checkpoint",
              checkpointed + 2000 <= sent < rows - 1, f"checkpoint at {checkpointed}, {sent} of {rows - 1} sent")
        client.close()
        server, _ = start_server(server_path, state_dir, "--checkpoint-every", "0.5", endpoint=endpoint)
        try:
            out, err = importer.communicate(timeout=180)
        except subprocess.TimeoutExpired:
            importer.kill()
            out, err = importer.communicate()
        client = Client(context, endpoint)
        back = stats(client, session)
        held = {s["name"]: s["rows"] for s in back.get("import_sources", [])}
        result = json.loads(out) if importer.returncode == 0 else {}
        check("an import whose server was killed midway finishes, says the session holds every row, and how many "
              "it sent again", f"holds all {rows - 1} rows" in err and result.get("lost", 0) > 0 and
              "sent again" in err, err[-600:])
        check("the session holds each of the log's rows once", back["env_steps"] == rows - 1 and
              held.get("trend.csv") == rows - 1, f"{back['env_steps']} env steps, sources {held}")
        kill(server)
        client.close()


def main():
    bin_dir = sys.argv[1]
    server_path = os.path.join(bin_dir, "tcrl-server")
    checks = []

    def check(name, ok, detail=""):
        checks.append((name, ok))
        print(("ok   " if ok else "FAIL ") + name + ("" if ok else f": {detail}"), flush=True)

    context = zmq.Context()
    rng = random.Random(5)
    with tempfile.TemporaryDirectory() as state_dir:
        # 1. Killed while training, no save ever sent.
        server, endpoint = start_server(server_path, state_dir, "--checkpoint-every", "0.5")
        client = Client(context, endpoint)
        session = client.call(op="create", algo="tc-dqn", obs_dim=4, action={"n": 2}, seed=3,
                              config={"learning_starts": 100, "batch": 16})["session"]
        train(client, session, 600, rng, 4)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and stats(client, session)["checkpoint"].get("env_steps", -1) < 600:
            time.sleep(0.05)  # polled: the periodic checkpoint reports itself in stats
        checkpointed = stats(client, session)["checkpoint"].get("env_steps", -1)
        check("a periodic checkpoint is reported in stats", checkpointed == 600, str(checkpointed))
        train(client, session, 100, rng, 4)  # steps after it: at most these are lost
        kill(server)
        client.close()

        server, endpoint = start_server(server_path, state_dir, "--checkpoint-every", "0.5")
        client = Client(context, endpoint)
        listed = [s["session"] for s in client.call(op="list")["sessions"]]
        check("after kill -9 the session is back", session in listed, str(listed))
        back = stats(client, session)
        check("it lost at most the steps since its last checkpoint",
              600 <= back["env_steps"] <= 700, str(back["env_steps"]))
        before = back["gradient_steps"]
        train(client, session, 200, rng, 4)
        later = stats(client, session)
        check("and it learns on", later["env_steps"] == back["env_steps"] + 200 and later["gradient_steps"] > before,
              f"{later['env_steps']} env steps, {later['gradient_steps']} gradient steps")
        client.call(op="close", session=session, discard=True)
        kill(server)
        client.close()

        # 2. Killed over and over while checkpoints are being written.
        big = {"replay_capacity": 1000000, "learning_starts": 1000000, "hidden": [8]}
        server, endpoint = start_server(server_path, state_dir, "--checkpoint-every", "0.05")
        client = Client(context, endpoint)
        session = client.call(op="create", algo="dqn", obs_dim=64, action={"n": 2}, seed=4, config=big)["session"]
        train(client, session, 4000, rng, 64)
        last = 0
        temporary = os.path.join(state_dir, session + ".ckpt.tmp")
        for round_ in range(6):
            writing = train(client, session, 20000, rng, 64, until=lambda: os.path.exists(temporary))
            kill(server)
            check(f"kill {round_ + 1} lands in the middle of a checkpoint write",
                  writing and os.path.exists(temporary), "no write was seen in 20 000 steps")
            client.close()
            server, endpoint = start_server(server_path, state_dir, "--checkpoint-every", "0.05")
            client = Client(context, endpoint)
            leftovers = [f for f in os.listdir(state_dir) if f.endswith(".tmp")]
            steps = stats(client, session)["env_steps"] if session in [
                s["session"] for s in client.call(op="list")["sessions"]] else -1
            check(f"kill {round_ + 1} during checkpoint writes: the session is back from a good checkpoint, "
                  f"no temporary left", steps >= last and not leftovers, f"{steps} env steps (before: {last}), "
                  f"left: {leftovers}, files: {sorted(os.listdir(state_dir))}")
            last = max(last, steps)

        # 3. Restarted, it answers at once; the session's requests ask to be retried until it is read.
        kill(server)
        client.close()
        started = time.monotonic()
        server, endpoint = start_server(server_path, state_dir, "--checkpoint-every", "0.05")
        client = Client(context, endpoint)
        hello = client.call_once(op="hello")
        answered_after = time.monotonic() - started
        replies = []
        while len(replies) < 1000 and not (replies and replies[-1].get("ok")):
            replies.append(client.call_once(op="stats", session=session))
        waiting = [r for r in replies if not r.get("ok")]
        check("a restarting server answers hello while it restores, and a restoring session asks to be retried",
              hello.get("ok") and replies[-1].get("ok") and all(
                  r["error"]["code"] == "unavailable" and r["error"].get("retry_after_ms", 0) > 0 for r in waiting),
              f"hello after {answered_after:.2f} s, {len(waiting)} retries, last: {replies[-1]}")

        # 4. SIGTERM with a session that cannot be saved: a directory where its checkpoint goes.
        os.mkdir(os.path.join(state_dir, session + ".ckpt.tmp"))
        open(os.path.join(state_dir, session + ".ckpt.tmp", "keep"), "w").close()
        server.send_signal(signal.SIGTERM)
        code = server.wait(timeout=30)
        check("SIGTERM exits non-zero when a session could not be saved", code != 0, str(code))
        client.close()
    # 5. Killed in the middle of an import.
    import_killed_midway(server_path, check, context)
    context.term()
    failed = sum(1 for _, ok in checks if not ok)
    print(f"{len(checks) - failed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    try:
        main()
    finally:
        for s in SERVERS:
            if s.poll() is None:
                s.kill()
                s.wait()
