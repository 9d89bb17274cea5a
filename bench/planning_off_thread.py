#!/usr/bin/env python3
"""What a planning session's plans cost the other clients: another session's step latency
while heat-pump mpc sessions plan, for two tcrl-server builds side by side (one that plans on
the network thread, one that plans on the learner threads).

For each round and each build: start tcrl-server, start --planners tcrl-heating clients
(mpc, the building-15min preset, which plans about 22 ms a decision), wait until each has
made --warm-acts decisions, then measure one small session's step round trips with
tcrl-loadgen (--op step, one client) for --seconds. Prints a line per run and a summary
(medians over rounds) as JSON.

    /usr/bin/python3 bench/planning_off_thread.py --bin A --bin B [--planners 2] [--rounds 3]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "clients", "python"))
import tcrl  # noqa: E402


def planners_ready(endpoint, wanted, warm_acts):
    """True once `wanted` mpc sessions have each timed warm_acts decisions."""
    with tcrl.Client(endpoint, timeout=2.0, retries=1) as client:
        sessions = [s for s in client.list() if s.get("algo") == "mpc"]
        if len(sessions) < wanted:
            return False
        for s in sessions:
            stats = client.session(s["session"]).stats()
            if stats.get("act_ms", {}).get("acts", 0) < warm_acts:
                return False
        return True


def planner_act_ms(endpoint):
    with tcrl.Client(endpoint, timeout=2.0, retries=1) as client:
        return [client.session(s["session"]).stats()["act_ms"] for s in client.list() if s.get("algo") == "mpc"]


def one_run(bin_dir, port, args):
    endpoint = f"tcp://127.0.0.1:{port}"
    server = subprocess.Popen([os.path.join(bin_dir, "tcrl-server"), "--endpoint", endpoint],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    clients = []
    try:
        time.sleep(0.5)
        for seed in range(args.planners):
            clients.append(subprocess.Popen(
                [os.path.join(bin_dir, "tcrl-heating"), "--endpoint", endpoint, "--algo", "mpc", "--preset",
                 "building-15min", "--seed", str(seed + 1), "--steps", "1000000", "--quiet", "--timeout-ms", "60000"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.time() + 300
        while not planners_ready(endpoint, args.planners, args.warm_acts):
            if time.time() > deadline:
                raise RuntimeError("the planning sessions did not warm up within 300 s")
            time.sleep(0.5)
        load = subprocess.run([os.path.join(bin_dir, "tcrl-loadgen"), "--endpoint", endpoint, "--op", "step",
                               "--clients", "1", "--seconds", str(args.seconds), "--rounds", "1"],
                              capture_output=True, text=True, check=True)
        measured = json.loads(load.stdout.strip().splitlines()[-1])
        acts = planner_act_ms(endpoint)
        return {"bin": bin_dir, "step_p50_us": measured["p50_us"], "step_p99_us": measured["p99_us"],
                "steps_per_s": measured["requests_per_s"],
                "planner_act_median_ms": statistics.median(a["median"] for a in acts)}
    finally:
        for c in clients:
            c.kill()
        server.terminate()
        server.wait()
        for c in clients:
            c.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", action="append", required=True, help="a build's bin directory (repeat: side by side)")
    parser.add_argument("--planners", type=int, default=2, help="heat-pump mpc sessions planning meanwhile (default 2)")
    parser.add_argument("--rounds", type=int, default=3, help="runs of each build, alternating (default 3)")
    parser.add_argument("--seconds", type=float, default=5.0, help="step measurement per run (default 5)")
    parser.add_argument("--warm-acts", type=int, default=200,
                        help="decisions each planning session has made before the measurement (default 200)")
    parser.add_argument("--port", type=int, default=5640, help="first port (default 5640)")
    args = parser.parse_args()
    runs = []
    port = args.port
    for r in range(args.rounds):
        for bin_dir in args.bin:
            run = one_run(bin_dir, port, args)
            port += 1
            run["round"] = r + 1
            print(json.dumps(run), flush=True)
            runs.append(run)
    summary = {}
    for bin_dir in args.bin:
        mine = [r for r in runs if r["bin"] == bin_dir]
        summary[bin_dir] = {key: statistics.median(r[key] for r in mine)
                            for key in ("step_p50_us", "step_p99_us", "steps_per_s", "planner_act_median_ms")}
    print(json.dumps({"planners": args.planners, "rounds": args.rounds, "median": summary}))


if __name__ == "__main__":
    main()
