#!/usr/bin/python3
"""Two copies of the Python package (two checkouts' clients/python), side by side: each
makes a DQN session on one running server and times N Session.act calls on one float32
observation, in alternating runs.

    bench/python_packages_side_by_side.py ENDPOINT OLD/clients/python NEW/clients/python [--runs 3] [-n 4000]
"""
import argparse
import statistics
import subprocess
import sys

ONE_RUN = """
import sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np, tcrl
client = tcrl.Client(sys.argv[2])
session = client.create_session(algo="dqn", obs_dim=4, action={"n": 2})
obs = np.zeros(4, dtype=np.float32)
for _ in range(300):
    session.act(obs)
n = int(sys.argv[3])
started = time.perf_counter()
for _ in range(n):
    session.act(obs)
print(n / (time.perf_counter() - started))
session.close()
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("endpoint")
    parser.add_argument("packages", nargs=2)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("-n", type=int, default=4000)
    args = parser.parse_args()
    rates = {p: [] for p in args.packages}
    for _ in range(args.runs):
        for package in args.packages:
            out = subprocess.run([sys.executable, "-c", ONE_RUN, package, args.endpoint, str(args.n)],
                                 capture_output=True, text=True, check=True)
            rates[package].append(float(out.stdout))
    for package, values in rates.items():
        print(f"{package}: {', '.join(f'{v:.0f}' for v in values)} act/s, median {statistics.median(values):.0f}")


if __name__ == "__main__":
    main()
