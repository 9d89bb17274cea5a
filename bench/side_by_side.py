#!/usr/bin/python3
"""Times whole commands side by side: each round runs every command once, in turn, so all
of them see the same machine load; prints each command's median wall time and its median
per-round ratio to the first command.

  bench/side_by_side.py --rounds 5 \\
      "build/bin/tcrl-train --env pendulum --algo tc-ddpg --steps 20000 --eval-episodes 0 --quiet" \\
      "build/bin/tcrl-train --env pendulum --algo ddpg --steps 20000 --eval-episodes 0 --quiet" \\
      "/path/to/a/peer/binary"

A command that fails stops the measurement with its error.
"""
import argparse
import shlex
import statistics
import subprocess
import sys
import time


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("commands", nargs="+", help="commands to time, each one quoted string")
    p.add_argument("--rounds", type=int, default=5)
    args = p.parse_args()
    if args.rounds < 1:
        p.error("--rounds must be at least 1")
    times = [[] for _ in args.commands]
    for r in range(args.rounds):
        for i, command in enumerate(args.commands):
            t0 = time.monotonic()
            out = subprocess.run(shlex.split(command), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            times[i].append(time.monotonic() - t0)
            if out.returncode != 0:
                sys.exit(f"side_by_side: {command!r} exited with {out.returncode}: {out.stderr.strip()[-300:]}")
        print(f"round {r + 1}: " + "  ".join(f"{t[-1]:.2f} s" for t in times), file=sys.stderr)
    print("| command | median wall s | all rounds | median ratio to the first |\n|---|---|---|---|")
    for command, t in zip(args.commands, times):
        ratio = statistics.median(a / b for a, b in zip(t, times[0]))
        print(f"| `{command}` | {statistics.median(t):.2f} | {', '.join(f'{x:.2f}' for x in t)} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
