#!/usr/bin/python3
"""Shadow mode on the cooling plant: a session that learned only from the incumbent's
actions (tcrl-cooling --shadow: the simple rule-based baseline, or the tuned rule with
--rule, drives the plant), then runs greedily, against that incumbent on the same held-out
evaluation days.

  bench/shadow.py --seeds 101-110 --steps 20000 --eval-episodes 10 [--rule P1,...,P9] [--algo tc-hybrid]
  bench/shadow.py --seeds 1-5 --set dqn_bc_weight=1 --set ddpg_bc_weight=0.4   # with behaviour cloning

Prints the distribution of the greedy day return of the shadow-trained policy and of the
incumbent, per seed and in all, and on how many seeds the policy did at least as well.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runs import seeds_of  # noqa: E402



def summary(command):
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(command)} failed: {done.stderr[-500:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])["summary"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin-dir", default=f"{ROOT}/build/bin")
    p.add_argument("--seeds", default="101-110")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--algo", default="tc-hybrid")
    p.add_argument("--rule", default=None, help="the tuned rule's parameters (default: the simple baseline)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting of the learning session (repeatable), e.g. dqn_bc_weight=1")
    args = p.parse_args()
    server = subprocess.Popen([f"{args.bin_dir}/tcrl-server", "--endpoint", "tcp://127.0.0.1:*", "--log-level", "error"],
                              stdout=subprocess.PIPE, text=True)
    endpoint = server.stdout.readline().strip().rsplit(" ", 1)[-1]
    rule = ["--rule", args.rule] if args.rule else []
    rows = []
    try:
        for seed in seeds_of(args.seeds):
            common = ["--seed", str(seed), "--eval-episodes", str(args.eval_episodes), "--json", "--quiet", *rule]
            settings = [flag for kv in args.set for flag in ("--set", kv)]
            learned = summary([f"{args.bin_dir}/tcrl-cooling", "--endpoint", endpoint, "--algo", args.algo, "--shadow",
                               "--steps", str(args.steps), *settings, *common])
            incumbent = summary([f"{args.bin_dir}/tcrl-cooling", "--baseline", *common])
            applied = learned["applied_actions"]
            rows.append((seed, learned["eval_mean_return"], incumbent["eval_mean_return"],
                         applied["agreed"] / max(1, applied["steps"])))
            print(f"seed {seed}: shadow-trained {rows[-1][1]:.2f}, incumbent {rows[-1][2]:.2f}, "
                  f"agreed {rows[-1][3]:.1%}", file=sys.stderr)
    finally:
        server.terminate()
        server.wait(timeout=30)
    who = "the tuned rule" if args.rule else "the simple baseline"
    print(f"{args.algo} trained {args.steps} env steps in shadow of {who}, greedy eval over {args.eval_episodes} days, "
          f"seeds {args.seeds}{', ' + ' '.join(args.set) if args.set else ''}\n")
    print("| seed | shadow-trained greedy day | incumbent greedy day | proposals that agreed while learning |")
    print("|---|---|---|---|")
    for seed, learned, incumbent, agreed in rows:
        print(f"| {seed} | {learned:.2f} | {incumbent:.2f} | {agreed:.1%} |")
    learned = [r[1] for r in rows]
    incumbent = [r[2] for r in rows]
    at_least = sum(1 for r in rows if r[1] >= r[2])
    print(f"\nmedian: shadow-trained {statistics.median(learned):.2f}, incumbent {statistics.median(incumbent):.2f}; "
          f"the shadow-trained policy did at least as well on {at_least} of {len(rows)} seeds")


if __name__ == "__main__":
    main()
