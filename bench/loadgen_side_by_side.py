#!/usr/bin/python3
"""tcrl-loadgen against several tcrl-server builds, alternating, in one sitting.

    bench/loadgen_side_by_side.py [--repeats 3] [--op act] [--clients 1] \\
        0.5=/tmp/v05/build/bin/tcrl-server now=build/bin/tcrl-server

Each repeat starts every server in turn (a fresh one each time, plaintext, loopback) and
runs one tcrl-loadgen on it (its own rounds of server then raw ZeroMQ echo, in the same
process). Prints, per server, each repeat's act p50 and its ratio to the echo, then the
median ratio: the figure that compares builds on a shared, noisy machine.
"""
import argparse
import json
import statistics
import subprocess
from pathlib import Path

TOP = Path(__file__).resolve().parent.parent


def run_once(server, loadgen, args):
    process = subprocess.Popen([server, "--endpoint", "tcp://127.0.0.1:*", "--log-level", "error"],
                               stdout=subprocess.PIPE, text=True)
    try:
        endpoint = process.stdout.readline().split()[-1]
        out = subprocess.run([loadgen, "--endpoint", endpoint, "--op", args.op, "--clients", str(args.clients),
                              "--rounds", str(args.rounds), "--seconds", str(args.seconds)],
                             check=True, capture_output=True, text=True).stdout
        return json.loads(out)
    finally:
        process.terminate()
        process.wait(timeout=60)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("servers", nargs="+", metavar="LABEL=PATH", help="tcrl-server binaries to compare")
    parser.add_argument("--loadgen", default=str(TOP / "build/bin/tcrl-loadgen"))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--op", choices=["act", "step"], default="act")
    parser.add_argument("--clients", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0)
    args = parser.parse_args()
    servers = []
    for item in args.servers:
        label, sep, path = item.partition("=")
        if not sep or not Path(path).is_file():
            parser.error(f"{item}: expected LABEL=PATH to a tcrl-server binary")
        servers.append((label, path))
    results = {label: [] for label, _ in servers}
    for repeat in range(args.repeats):
        for label, path in servers:
            r = run_once(path, args.loadgen, args)
            results[label].append(r)
            print(f"repeat {repeat + 1}/{args.repeats} {label}: p50 {r['p50_us']:.1f} us, echo {r['echo']['p50_us']:.1f} us,"
                  f" ratio {r['p50_ratio_to_echo']:.3f}, errors {r['errors']}", flush=True)
    print(f"\n| server | {args.op} p50 us (median) | echo p50 us | p50 / echo per repeat | median p50 / echo | errors |")
    print("|---|---|---|---|---|---|")
    for label, _ in servers:
        rs = results[label]
        ratios = [r["p50_ratio_to_echo"] for r in rs]
        print(f"| {label} | {statistics.median(r['p50_us'] for r in rs):.1f} | "
              f"{statistics.median(r['echo']['p50_us'] for r in rs):.1f} | "
              f"{', '.join(f'{x:.2f}' for x in ratios)} | **{statistics.median(ratios):.2f}** | "
              f"{sum(r['errors'] for r in rs)} |")
    failed = [label for label, _ in servers if any(r["errors"] for r in results[label])]
    if failed:
        # An error reply is quicker than the op it refuses: its latency is no figure.
        raise SystemExit(f"error replies from {', '.join(failed)}: those figures do not measure {args.op}")


if __name__ == "__main__":
    main()
