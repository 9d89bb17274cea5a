#!/usr/bin/python3
"""Latency of other clients while one client feeds a heavy session (512-512 nets, batch
512, 64 updates per step), and the time SIGTERM takes then, for one or more tcrl-server
builds measured in alternating rounds on this machine.

Usage: bench/latency_under_load.py [--rounds N] [--repeats R] SERVER [SERVER ...]
  e.g. bench/latency_under_load.py build/bin/tcrl-server /tmp/old/build/bin/tcrl-server

The scenario is tests/service/check_robustness.py's (the test asserts p99 < 50 ms and
SIGTERM < 10 s on the current build); this prints, per server and op, the median, p99
and max over all repeats, the unanswered count (each request waits at most 2 s; timing
stops after 10 unanswered), and the SIGTERM exit times.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "service"))
from check_robustness import measure_heavy_load, percentile  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("servers", nargs="+", help="tcrl-server executables to compare")
    parser.add_argument("--rounds", type=int, default=300, help="hello+act+stats triples timed per run (default 300)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per server, alternating (default 3)")
    args = parser.parse_args()
    for path in args.servers:
        if not os.access(path, os.X_OK):
            parser.error(f"{path} is not an executable")
    results = {path: [] for path in args.servers}
    for repeat in range(args.repeats):
        for path in args.servers:
            print(f"run {repeat + 1}/{args.repeats}: {path}", file=sys.stderr, flush=True)
            results[path].append(measure_heavy_load(path, rounds=args.rounds))
    for path, runs in results.items():
        print(f"{path}:")
        for op in ("hello", "act", "stats"):
            values = [v for run in runs for v in run["latency"][op]]
            asked = sum(len(run["latency"][op]) for run in runs)
            if values:
                print(f"  {op:5s}: median {1000 * percentile(values, 0.5):8.2f} ms, p99 {1000 * percentile(values, 0.99):8.2f} ms, "
                      f"max {1000 * max(values):8.2f} ms over {asked} answered")
            else:
                print(f"  {op:5s}: none answered")
        print(f"  unanswered (2 s each): {[run['unanswered'] for run in runs]}; "
              f"most queued transitions: {[run['max_pending'] for run in runs]}")
        exits = ", ".join(f"{run['exit_s']:.2f} s" for run in runs)
        print(f"  SIGTERM exit: {exits}; checkpoints written: {[len(run['saved']) for run in runs]}")


if __name__ == "__main__":
    main()
