#!/usr/bin/python3
"""End-to-end check of the real executables: tcrl-server on a free loopback port, the env
clients creating, joining and training sessions, flag errors, and a clean SIGTERM stop.

Usage: check_executables.py BIN_DIR
"""
import json
import math
import os
import tempfile
import signal
import subprocess
import sys


def start_server(bin_dir, endpoint, state_dir):
    server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", endpoint, "--state-dir", state_dir,
                               "--log-level", "warn"], stdout=subprocess.PIPE, text=True)
    line = server.stdout.readline().strip()
    return server, line.rsplit(" ", 1)[-1]


def restart_pauses_the_client(bin_dir, check):
    """A server restart (checkpoint at SIGTERM, restore at start) pauses a client, which
    reconnects and finishes its run in the restored session."""
    with tempfile.TemporaryDirectory() as state_dir:
        server, endpoint = start_server(bin_dir, "tcp://127.0.0.1:*", state_dir)
        client = subprocess.Popen([f"{bin_dir}/tcrl-cartpole", "--endpoint", endpoint, "--steps", "6000", "--json",
                                   "--quiet", "--eval-episodes", "0", "--timeout-ms", "300", "--retries", "100"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # restart once the client's session exists and has learned something
        for _ in range(200):
            if any(f.endswith(".ckpt") for f in os.listdir(state_dir)) or server.poll() is not None:
                break
            listed = subprocess.run([sys.executable, "-c", LIST_SCRIPT, endpoint], capture_output=True, text=True)
            if listed.stdout.strip() not in ("", "0"):
                break
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=10)
        saved = [f for f in os.listdir(state_dir) if f.endswith(".ckpt")]
        check("SIGTERM saves the session to the state dir", len(saved) == 1, str(saved))
        server, _ = start_server(bin_dir, endpoint, state_dir)
        try:
            out, err = client.communicate(timeout=120)
            summary = json.loads(out.strip().splitlines()[-1])["summary"] if client.returncode == 0 else {}
            check("the client reconnects to the restarted server and finishes",
                  summary.get("steps") == 6000 and summary.get("retries", 0) > 0, err[-500:])
            check("the restored session kept learning", summary.get("session_env_steps", 0) >= 5000, str(summary.get("session_env_steps")))
        finally:
            server.send_signal(signal.SIGTERM)
            server.wait(timeout=10)


def a_kill_between_checkpoints_is_told(bin_dir, check):
    """A server killed (kill -9) after a save, restarted from that older checkpoint: the
    client's next reply says how many of its steps the session holds, and the client says
    loudly how many were lost."""
    with tempfile.TemporaryDirectory() as state_dir:
        server, endpoint = start_server(bin_dir, "tcp://127.0.0.1:*", state_dir)
        client = subprocess.Popen([f"{bin_dir}/tcrl-cartpole", "--endpoint", endpoint, "--steps", "60000", "--json",
                                   "--quiet", "--eval-episodes", "0", "--timeout-ms", "300", "--retries", "200",
                                   "--actor", "plant"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        saved_at = None
        for _ in range(400):
            listed = subprocess.run([sys.executable, "-c", LIST_SCRIPT, endpoint], capture_output=True, text=True)
            steps = int(listed.stdout.strip() or 0)
            if steps >= 2000 and saved_at is None:  # a save that failed (a busy machine) is tried again
                saved = subprocess.run([sys.executable, "-c", SAVE_SCRIPT, endpoint], capture_output=True, text=True)
                if saved.stdout.strip().isdigit():
                    saved_at = int(saved.stdout.strip())
            if saved_at is not None and steps >= saved_at + 3000:
                break
        check("the session was saved before the kill", saved_at is not None, "no save succeeded")
        server.send_signal(signal.SIGKILL)
        server.wait(timeout=10)
        server, _ = start_server(bin_dir, endpoint, state_dir)
        try:
            out, err = client.communicate(timeout=120)
            summary = json.loads(out.strip().splitlines()[-1])["summary"] if client.returncode == 0 else {}
            lost = summary.get("lost_env_steps", 0)
            check("after a kill -9 the client says loudly how many steps the session went back",
                  "WARNING: session" in err and "restored it from an older checkpoint" in err and lost >= 3000, f"lost {lost}: {err[-600:]}")
            check("and the restored session holds the rest",
                  summary.get("session_env_steps") == 60000 - lost, f"{summary.get('session_env_steps')} + {lost}")
        finally:
            server.send_signal(signal.SIGTERM)
            server.wait(timeout=10)


# Saves the session that learned most (a create the client retried after a timeout may
# have left an empty one beside it); prints the env steps the checkpoint holds.
SAVE_SCRIPT = """
import sys
sys.path.insert(0, %r)
import tcrl
with tcrl.Client(sys.argv[1]) as c:
    s = max(c.list(), key=lambda listed: listed["env_steps"])["session"]
    print(c.session(s).save()["env_steps"])
""" % os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "clients", "python")


def curve_clients(bin_dir, check):
    """Keys from tcrl-keygen: the bundled client with an authorized key trains through a
    CURVE server on a wildcard address; one with an unknown key is told so at once."""
    with tempfile.TemporaryDirectory() as keys:
        for where, name in (("server", "server"), ("authorized", "plant-a"), ("unknown", "plant-b")):
            made = subprocess.run([f"{bin_dir}/tcrl-keygen", f"{keys}/{where}", name], capture_output=True, text=True)
            check(f"tcrl-keygen writes {name}'s pair", made.returncode == 0 and "public key" in made.stdout, made.stderr)
        server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", "tcp://0.0.0.0:*", "--log-level", "warn",
                                   "--curve-secret-key", f"{keys}/server/server.key_secret",
                                   "--authorized-keys", f"{keys}/authorized"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        port = server.stdout.readline().strip().rsplit(":", 1)[-1]
        try:
            def cartpole(who, where):
                command = [f"{bin_dir}/tcrl-cartpole", "--endpoint", f"tcp://127.0.0.1:{port}",
                           "--server-key", f"{keys}/server/server.key",
                           "--client-key", f"{keys}/{where}/{who}.key_secret", "--steps", "500",
                           "--eval-episodes", "0", "--json", "--quiet"]
                try:
                    return subprocess.run(command, capture_output=True, text=True, timeout=120)
                except subprocess.TimeoutExpired as e:  # a failed check that says what the client printed
                    said = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else (e.stderr or "")
                    return subprocess.CompletedProcess(command, -1, "", f"timed out after 120 s: {said[-500:]}")
            trained = cartpole("plant-a", "authorized")
            summary = json.loads(trained.stdout.strip().splitlines()[-1])["summary"] if trained.returncode == 0 else {}
            check("an authorized key trains through a CURVE server", summary.get("steps") == 500, trained.stderr[-500:])
            refused = cartpole("plant-b", "unknown")
            check("an unknown key is refused with a clear message",
                  refused.returncode == 1 and "refused this client's CURVE key" in refused.stderr, refused.stderr)
        finally:
            server.send_signal(signal.SIGTERM)
            _, err = server.communicate(timeout=10)
        check("the CURVE server stopped cleanly and did not warn of plaintext",
              server.returncode == 0 and "without CURVE" not in err, err[-500:])


HELLO_SCRIPT = """
import sys, zmq, msgpack
s = zmq.Context().socket(zmq.DEALER); s.connect(sys.argv[1])
s.send_multipart([b"", msgpack.packb({"v": 1, "op": "hello"})])
s.send_multipart([b"", msgpack.packb({"v": 1, "op": "stats", "session": 'nope"\\n'})])
print(msgpack.unpackb(s.recv_multipart()[-1])["limits"]["max_sessions"])
s.recv_multipart()
"""


def config_file_and_json_logs(bin_dir, check):
    """--config FILE sets flags (the command line wins; an unknown setting is refused), and
    --log-format json writes one JSON object per line, rejected requests at debug."""
    with tempfile.TemporaryDirectory() as tmp:
        config = os.path.join(tmp, "tcrl-server.toml")
        with open(config, "w") as f:
            f.write('# test settings\nendpoint = "tcp://127.0.0.1:*"\nmax-sessions = 3\nlog-format = "json"\n'
                    'log-level = "debug"\nmax-batch = 9\n')
        server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--config", config, "--max-sessions", "5"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
        hello = subprocess.run([sys.executable, "-c", HELLO_SCRIPT, endpoint], capture_output=True, text=True)
        server.send_signal(signal.SIGTERM)
        _, err = server.communicate(timeout=10)
        check("--config sets the flags and the command line wins", hello.stdout.strip() == "5", hello.stderr)
        lines = [json.loads(line) for line in err.splitlines()] if err.strip() else []
        check("--log-format json writes one JSON object per line",
              lines and all({"time", "level", "logger", "message"} <= set(line) for line in lines), err[-500:])
        check("a rejected request is logged at debug with its code",
              any(line["level"] == "debug" and "unknown_session" in line["message"] for line in lines), err[-500:])
        with open(config, "a") as f:
            f.write("max-sesions = 4\n")
        misspelt = subprocess.run([f"{bin_dir}/tcrl-server", "--config", config], capture_output=True, text=True,
                                  timeout=10)
        check("a misspelt setting in the config file is refused", misspelt.returncode == 2 and "max-sesions" in
              misspelt.stderr, misspelt.stderr)


# Prints the env steps of the session that learned most, 0 below 1000 or without one.
LIST_SCRIPT = """
import sys, zmq, msgpack
s = zmq.Context().socket(zmq.DEALER); s.setsockopt(zmq.LINGER, 0); s.RCVTIMEO = 1000; s.connect(sys.argv[1])
s.send_multipart([b"", msgpack.packb({"v": 1, "op": "list"})])
steps = max((listed["env_steps"] for listed in msgpack.unpackb(s.recv_multipart()[-1])["sessions"]), default=0)
print(steps if steps > 1000 else 0)
"""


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

        # the cooling plant's tuned rule (bench/results/cooling_rules.json) as the incumbent
        residual = ["--residual", "--rule", "23.8462,0.167,13.731,13.9087,8.2124,2.8784,13.3577,0.0426,13.9505",
                    "--preset", "building-15min", "--steps", "2000", "--eval-episodes", "1", "--seed", "3", "--json"]
        served = client("cooling", *residual)
        # the preset's --keep-best is tcrl-train's alone: off here, both evaluate the final policy
        local = subprocess.run([f"{bin_dir}/tcrl-train", "--env", "cooling", "--quiet", "--keep-best", "0", *residual],
                               capture_output=True, text=True, timeout=120)
        summaries = [json.loads(r.stdout.strip().splitlines()[-1])["summary"] if r.returncode == 0 else {}
                     for r in (served, local)]
        check("a residual session learns through the server as tcrl-train --residual does in process",
              summaries[0].get("residual") is True and summaries[0].get("eval_returns") is not None and
              all(summaries[0].get(k) == summaries[1].get(k) for k in ("returns", "eval_returns")),
              served.stderr + local.stderr)

        # An mpc session, its steps and evaluation acts carrying the plant's forecast, plans as
        # tcrl-train's does in process: 2 days of identification, then a day of planning.
        planning = ["--algo", "mpc", "--steps", "288", "--eval-episodes", "1", "--seed", "3", "--json"]
        served = client("cooling", *planning)
        local = subprocess.run([f"{bin_dir}/tcrl-train", "--env", "cooling", "--quiet", *planning],
                               capture_output=True, text=True, timeout=120)
        summaries = [json.loads(r.stdout.strip().splitlines()[-1])["summary"] if r.returncode == 0 else {}
                     for r in (served, local)]
        check("an mpc session plans through the server with the plant's forecast as tcrl-train does in process",
              summaries[0].get("eval_returns") is not None and
              all(summaries[0].get(k) == summaries[1].get(k) for k in ("returns", "eval_returns")) and
              summaries[0]["eval_returns"][0] > -60.0,  # random actions cost about -150 a day, the rule -45
              served.stderr + local.stderr + str([s.get("eval_returns") for s in summaries]))

        # A guard rail's fallback in a residual session: the client applies the residual that
        # corrects nothing, so the plant gets the incumbent's action, and tells the session.
        with tempfile.TemporaryDirectory() as tmp:
            guards = os.path.join(tmp, "guards.json")
            with open(guards, "w") as f:
                json.dump({"safe_ranges": [{"obs": 0, "low": 19.0, "high": 23.0}], "fallback_hold_steps": 1}, f)
            fell_back = client("cooling", "--residual", "--guards", guards, "--steps", "960", "--eval-episodes", "0",
                               "--json")
            fb = json.loads(fell_back.stdout.strip().splitlines()[-1])["summary"] if fell_back.returncode == 0 else {}
            check("a residual session's fallback applies the incumbent (no correction) and says so",
                  0 < fb.get("applied_actions", {}).get("steps", 0) <= fb.get("fallback_steps", 0),
                  fell_back.stderr[-500:])
        kept = subprocess.run([f"{bin_dir}/tcrl-train", "--steps", "3000", "--keep-best", "5", "--eval-episodes", "1",
                               "--json"], capture_output=True, text=True, timeout=120)
        kept_best = json.loads(kept.stdout.strip().splitlines()[-1])["summary"]["kept_best"] if kept.returncode == 0 else {}
        check("tcrl-train --keep-best says which policy it kept, in the summary and the closing line",
              isinstance(kept_best, dict) and kept_best.get("validations", 0) > 1 and
              f"kept the policy of episode {kept_best.get('episode')} " in kept.stderr, kept.stderr)
        # Shadow mode clones the incumbent: seed 101, 20 000 steps in the simple baseline's shadow
        # (bench/RESULTS.md, "Shadow mode": within 0.1 % of it on 9 of 10 held-out seeds).
        shadow_args = ["--seed", "101", "--eval-episodes", "3", "--json"]
        shadowed = client("cooling", "--shadow", "--steps", "20000", *shadow_args)
        baseline = subprocess.run([f"{bin_dir}/tcrl-cooling", "--baseline", "--quiet", *shadow_args],
                                  capture_output=True, text=True, timeout=120)
        means = [json.loads(r.stdout.strip().splitlines()[-1])["summary"]["eval_mean_return"] if r.returncode == 0
                 else None for r in (shadowed, baseline)]
        check("a session trained in shadow mode (with its behaviour cloning) runs about as well as the incumbent",
              None not in means and means[0] >= means[1] * 1.01, f"{means} {shadowed.stderr[-300:]}")
        served_kept = client("cartpole", "--steps", "3000", "--keep-best", "5", "--validation-episodes", "2",
                             "--eval-episodes", "1", "--json")
        served_summary = json.loads(served_kept.stdout.strip().splitlines()[-1])["summary"] if served_kept.returncode == 0 else {}
        served_best = served_summary.get("kept_best") or {}
        check("an env client's --keep-best validates in the session's evaluation rounds, which keep the best",
              served_best.get("validations", 0) > 1 and served_summary.get("session_env_steps") == 3000,
              served_kept.stderr)
        building = [f"{bin_dir}/tcrl-train", "--env", "cooling", "--preset", "building-15min", "--steps", "300",
                    "--eval-episodes", "1", "--json", "--quiet"]
        kept_by = {flags: subprocess.run(building + list(flags), capture_output=True, text=True, timeout=120)
                   for flags in ((), ("--keep-best", "0"))}
        kept_by = {flags: json.loads(r.stdout.strip().splitlines()[-1])["summary"].get("kept_best", "missing")
                   if r.returncode == 0 else "failed" for flags, r in kept_by.items()}
        check("tcrl-train's building preset keeps the best policy, and --keep-best 0 turns that off",
              isinstance(kept_by[()], dict) and kept_by[()].get("validations") == 1 and kept_by[("--keep-best", "0")] is None,
              str(kept_by))
        negative = subprocess.run([f"{bin_dir}/tcrl-train", "--keep-best", "-1"], capture_output=True, text=True)
        check("tcrl-train --keep-best -1 is refused", negative.returncode == 2 and "--keep-best" in negative.stderr,
              negative.stderr)
        bad = client("pendulum", "--set", "actor_lr=7", "--steps", "10")
        check("a bad setting is refused by the server with its field named",
              bad.returncode == 2 and "actor_lr" in bad.stderr, bad.stderr)
        unknown = client("cartpole", "--session", "0000000000000000", "--steps", "10")
        check("an unknown session is a clear error", unknown.returncode == 1 and "unknown_session" in unknown.stderr,
              unknown.stderr)
        flag = client("cartpole", "--bogus")
        check("a wrong flag is exit code 2", flag.returncode == 2, str(flag.returncode))
        for exe in ("tcrl-server", "tcrl-cartpole", "tcrl-pendulum", "tcrl-cooling", "tcrl-heating", "tcrl-train",
                    "tcrl-env-replay", "tcrl-loadgen", "tcrl-bench-gradient-steps", "tcrl-bench-plant-reference",
                    "tcrl-bench-plan-cost", "tcrl-bench-plant-model", "tcrl-bench-plant-planner", "tcrl-keygen"):
            h = subprocess.run([f"{bin_dir}/{exe}", "--help"], capture_output=True, text=True)
            check(f"{exe} --help", h.returncode == 0 and "--help" in h.stdout, h.stderr)
        bench = subprocess.run([f"{bin_dir}/tcrl-bench-gradient-steps", "--steps", "20", "--repeats", "1"],
                               capture_output=True, text=True)
        measured = [json.loads(line)["algo"] for line in bench.stdout.splitlines()] if bench.returncode == 0 else []
        check("tcrl-bench-gradient-steps measures every algorithm by default",
              sorted(measured) == sorted(["tc-dqn", "dqn", "tc-ddpg", "ddpg", "tc-hybrid", "hybrid"]), bench.stderr)
        plans = subprocess.run([f"{bin_dir}/tcrl-bench-plan-cost", "--decisions", "10", "--horizon", "4", "--samples",
                                "16", "--iterations", "2", "--ensembles", "1", "3"], capture_output=True, text=True)
        timed = [json.loads(line) for line in plans.stdout.splitlines()] if plans.returncode == 0 else []
        check("tcrl-bench-plan-cost times a decision per ensemble size, its FLOPs growing with the ensemble",
              [t["ensemble"] for t in timed] == [1, 3] and all(t["median_ms"] > 0 and t["check"] for t in timed) and
              timed[1]["model_gflop_per_decision"] == 3 * timed[0]["model_gflop_per_decision"], plans.stderr)
        refused = subprocess.run([f"{bin_dir}/tcrl-bench-plan-cost", "--samples", "2"], capture_output=True, text=True)
        check("tcrl-bench-plan-cost refuses a bad option with the reason", refused.returncode != 0 and
              "--samples" in refused.stderr, refused.stderr)
        fit = subprocess.run([f"{bin_dir}/tcrl-bench-plant-model", "--seeds", "101", "--days", "3", "--eval-days", "1"],
                             capture_output=True, text=True)
        fitted = [json.loads(line) for line in fit.stdout.splitlines()] if fit.returncode == 0 else []
        check("tcrl-bench-plant-model learns the cooling zones from 3 days to well under 0.1 K a step",
              len(fitted) == 1 and fitted[0]["linear"]["zone_one_step_k"] < 0.1, fit.stderr)
        planned = subprocess.run([f"{bin_dir}/tcrl-bench-plant-planner", "--seeds", "101", "--days", "3",
                                  "--eval-days", "1", "--horizon", "8", "--samples", "16", "--iterations", "2",
                                  "--elites", "4"], capture_output=True, text=True)
        day = [json.loads(line) for line in planned.stdout.splitlines()] if planned.returncode == 0 else []
        check("tcrl-bench-plant-planner plans a day with the learned model and times its decisions",
              len(day) == 1 and math.isfinite(day[0]["return"]) and day[0]["plan_ms_median"] > 0, planned.stderr)
        bad_plan = subprocess.run([f"{bin_dir}/tcrl-bench-plant-planner", "--seeds", "101", "--days", "1",
                                   "--eval-days", "1", "--samples", "16", "--elites", "40"], capture_output=True, text=True)
        check("tcrl-bench-plant-planner refuses elites beyond its samples with the reason",
              bad_plan.returncode == 2 and "elites <= samples" in bad_plan.stderr, bad_plan.stderr)
        heat = subprocess.run([f"{bin_dir}/tcrl-bench-plant-reference", "--plant", "heating", "--controller",
                               "identified-mpc", "--seeds", "101", "--days", "1"], capture_output=True, text=True)
        check("the identified-model MPC says it is built for the cooling plant only",
              heat.returncode == 2 and "cooling plant only" in heat.stderr, heat.stderr)
    finally:
        if server.poll() is None:
            server.send_signal(signal.SIGTERM)
        code = server.wait(timeout=10)
    check("SIGTERM stops the server cleanly", code == 0, str(code))
    restart_pauses_the_client(bin_dir, check)
    a_kill_between_checkpoints_is_told(bin_dir, check)
    curve_clients(bin_dir, check)
    config_file_and_json_logs(bin_dir, check)
    failed = sum(1 for _, ok in checks if not ok)
    print(f"{len(checks) - failed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
