#!/usr/bin/python3
"""End-to-end check of the real executables: tcrl-server on a free loopback port, the env
clients creating, joining and training sessions, flag errors, and a clean SIGTERM stop.

Usage: check_executables.py BIN_DIR
"""
import json
import signal
import subprocess
import sys


def main():
    bin_dir = sys.argv[1]
    checks = []

    def check(name, ok, detail=""):
        checks.append((name, ok))
        print(("ok   " if ok else "FAIL ") + name + ("" if ok else ": " + detail))

    server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", "tcp://127.0.0.1:*", "--learner", "sync",
                               "--log-level", "warn"], stdout=subprocess.PIPE, text=True)
    try:
        line = server.stdout.readline().strip()
        endpoint = line.rsplit(" ", 1)[-1]
        check("server prints its endpoint", line.startswith("tcrl-server listening on tcp://127.0.0.1:"), line)

        def client(env, *args, timeout=120):
            return subprocess.run([f"{bin_dir}/tcrl-{env}", "--endpoint", endpoint, "--quiet", *args],
                                  capture_output=True, text=True, timeout=timeout)

        created = client("cartpole", "--create-only", "--seed", "4")
        session = created.stdout.strip()
        check("--create-only prints a session id", created.returncode == 0 and len(session) == 16, created.stderr)

        run = client("cartpole", "--session", session, "--steps", "1500", "--json", "--eval-episodes", "1")
        summary = json.loads(run.stdout.strip().splitlines()[-1])["summary"] if run.returncode == 0 else {}
        check("a client joins the session and reports a summary",
              summary.get("session") == session and summary.get("steps") == 1500, run.stderr)

        joined = client("cartpole", "--session", session, "--steps", "500", "--json", "--eval-episodes", "0")
        second = json.loads(joined.stdout.strip().splitlines()[-1])["summary"] if joined.returncode == 0 else {}
        check("a second actor stream adds to the same session", second.get("session_env_steps") == 2000, joined.stderr)

        pend = client("pendulum", "--steps", "400", "--json", "--eval-episodes", "1", "--set", "learning_starts=100")
        check("the pendulum client trains a DDPG session", pend.returncode == 0 and
              json.loads(pend.stdout.strip().splitlines()[-1])["summary"]["episodes"] == 2, pend.stderr)

        bad = client("pendulum", "--set", "actor_lr=7", "--steps", "10")
        check("a bad setting is refused by the server with its field named",
              bad.returncode == 2 and "actor_lr" in bad.stderr, bad.stderr)
        unknown = client("cartpole", "--session", "0000000000000000", "--steps", "10")
        check("an unknown session is a clear error", unknown.returncode == 1 and "unknown_session" in unknown.stderr,
              unknown.stderr)
        flag = client("cartpole", "--bogus")
        check("a wrong flag is exit code 2", flag.returncode == 2, str(flag.returncode))
        for exe in ("tcrl-server", "tcrl-cartpole", "tcrl-pendulum", "tcrl-train", "tcrl-env-replay",
                    "tcrl-loadgen", "tcrl-bench-gradient-steps"):
            h = subprocess.run([f"{bin_dir}/{exe}", "--help"], capture_output=True, text=True)
            check(f"{exe} --help", h.returncode == 0 and "--help" in h.stdout, h.stderr)
    finally:
        server.send_signal(signal.SIGTERM)
        code = server.wait(timeout=10)
    check("SIGTERM stops the server cleanly", code == 0, str(code))
    failed = sum(1 for _, ok in checks if not ok)
    print(f"{len(checks) - failed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
