#!/usr/bin/python3
"""What CURVE costs a request: tcrl-loadgen against a plaintext tcrl-server and a CURVE
one, both running at once and measured in alternating runs so both see the same machine.

    bench/curve_cost.py build/bin [--clients 1 4] [--runs 3] [--op act]

Prints one JSON line per (clients, mode) with the medians over runs of the loadgen
medians (requests_per_s, p50_us, p99_us), and the CURVE/plaintext ratios.
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile


def start(bin_dir, *flags):
    server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", "tcp://127.0.0.1:*", "--log-level", "warn",
                               *flags], stdout=subprocess.PIPE, text=True)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


def loadgen(bin_dir, endpoint, clients, op, keys=()):
    out = subprocess.run([f"{bin_dir}/tcrl-loadgen", "--endpoint", endpoint, "--clients", str(clients), "--op", op,
                          "--rounds", "3", "--seconds", "1", *keys], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bin_dir")
    parser.add_argument("--clients", type=int, nargs="+", default=[1, 4])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--op", default="act", choices=["act", "step"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as keys:
        for where, name in (("server", "server"), ("clients", "bench")):
            subprocess.run([f"{args.bin_dir}/tcrl-keygen", f"{keys}/{where}", name], check=True, capture_output=True)
        plain, plain_endpoint = start(args.bin_dir)
        curve, curve_endpoint = start(args.bin_dir, "--curve-secret-key", f"{keys}/server/server.key_secret",
                                      "--authorized-keys", f"{keys}/clients")
        client_keys = ["--server-key", f"{keys}/server/server.key", "--client-key", f"{keys}/clients/bench.key_secret"]
        try:
            for clients in args.clients:
                runs = {"plaintext": [], "curve": []}
                for run in range(args.runs):
                    runs["plaintext"].append(loadgen(args.bin_dir, plain_endpoint, clients, args.op))
                    runs["curve"].append(loadgen(args.bin_dir, curve_endpoint, clients, args.op, client_keys))
                    print(f"clients {clients}, run {run + 1}/{args.runs}: p50 {runs['plaintext'][-1]['p50_us']:.0f} "
                          f"vs {runs['curve'][-1]['p50_us']:.0f} us (plaintext vs CURVE)", file=sys.stderr)
                medians = {mode: {field: statistics.median(r[field] for r in rs)
                                  for field in ("requests_per_s", "p50_us", "p99_us")} for mode, rs in runs.items()}
                for mode, m in medians.items():
                    print(json.dumps({"op": args.op, "clients": clients, "mode": mode, **m}))
                print(json.dumps({"op": args.op, "clients": clients, "curve_over_plaintext": {
                    field: medians["curve"][field] / medians["plaintext"][field] for field in medians["curve"]}}))
        finally:
            for server in (plain, curve):
                server.terminate()
                server.wait(timeout=20)


if __name__ == "__main__":
    main()
