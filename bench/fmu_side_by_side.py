#!/usr/bin/python3
"""The cooling plant through tcrl-fmu (its in-tree FMU and envs/fmu/cooling_plant.toml)
against tcrl-cooling, side by side through one tcrl-server:

  --speed: each round runs both clients once, in turn, for --steps env steps, learning
  (the defaults) and serving only (learning_starts beyond the run); prints the median
  wall time and env steps/s of each and the median per-round ratio FMU/tcrl-cooling.
  --learning: tc-hybrid through each client on --seeds, --steps env steps each, then a
  greedy evaluation over --eval-episodes days; prints the distributions of the greedy day
  return and cost, and a Mann-Whitney test of FMU against tcrl-cooling.

  bench/fmu_side_by_side.py --speed --rounds 5 --steps 9600
  bench/fmu_side_by_side.py --learning --seeds 101-110 --steps 20000 --eval-episodes 10
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import stats  # noqa: E402
from runs import seeds_of  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))



def start_server(bin_dir):
    server = subprocess.Popen([f"{bin_dir}/tcrl-server", "--endpoint", "tcp://127.0.0.1:*", "--log-level", "error"],
                              stdout=subprocess.PIPE, text=True)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


def client(bin_dir, fmu_dir, which, endpoint, seed, steps, eval_episodes, extra=()):
    if which == "fmu":
        head = [f"{bin_dir}/tcrl-fmu", "--fmu", f"{fmu_dir}/cooling_plant.fmu", "--map",
                f"{ROOT}/envs/fmu/cooling_plant.toml"]
    else:
        head = [f"{bin_dir}/tcrl-cooling"]
    command = head + ["--endpoint", endpoint, "--algo", "tc-hybrid", "--seed", str(seed), "--steps", str(steps),
                      "--eval-episodes", str(eval_episodes), "--json", "--quiet", *extra]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(command)} failed: {done.stderr[-500:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])["summary"]


def speed(args, endpoint):
    serving = ("--set", "dqn_learning_starts=1000000000", "--set", "ddpg_learning_starts=1000000000")
    print(f"{args.rounds} rounds of {args.steps} env steps each, tc-hybrid, one tcrl-server (async learner)\n")
    print("| mode | tcrl-cooling wall s | tcrl-fmu wall s | tcrl-cooling steps/s | tcrl-fmu steps/s | FMU / tcrl-cooling wall (median of rounds) |")
    print("|---|---|---|---|---|---|")
    for mode, extra in (("learning (defaults)", ()), ("serving only (no gradient steps)", serving)):
        walls = {"cooling": [], "fmu": []}
        rates = {"cooling": [], "fmu": []}
        for r in range(args.rounds):
            for which in ("cooling", "fmu"):
                s = client(args.bin_dir, args.fmu_dir, which, endpoint, 1 + r, args.steps, 0, extra)
                walls[which].append(s["wall_s"])
                rates[which].append(s["env_steps_per_s"])
        ratio = statistics.median(f / c for f, c in zip(walls["fmu"], walls["cooling"]))
        print(f"| {mode} | {statistics.median(walls['cooling']):.3f} | {statistics.median(walls['fmu']):.3f} | "
              f"{statistics.median(rates['cooling']):.0f} | {statistics.median(rates['fmu']):.0f} | {ratio:.3f} |")


def learning(args, endpoint):
    results = {"cooling": [], "fmu": []}
    for seed in seeds_of(args.seeds):
        for which in ("cooling", "fmu"):
            s = client(args.bin_dir, args.fmu_dir, which, endpoint, seed, args.steps, args.eval_episodes)
            results[which].append(s)
            print(f"seed {seed} {which:8} greedy day {s['eval_mean_return']:.2f}", file=sys.stderr)
    print(f"tc-hybrid, {args.steps} env steps, greedy eval over {args.eval_episodes} days, seeds {args.seeds}\n")
    print("| client | greedy day return: median (quartiles) | worst | cost EUR/day median | violation K·h/day median |")
    print("|---|---|---|---|---|")
    returns = {}
    for which, label in (("cooling", "tcrl-cooling"), ("fmu", "tcrl-fmu + cooling_plant.fmu")):
        rs = [s["eval_mean_return"] for s in results[which]]
        returns[which] = rs
        q1, med, q3 = stats.quartiles(rs)
        totals = [s["eval_totals"] for s in results[which]]
        cost = statistics.median(t["cost"] for t in totals)
        violation = statistics.median(t.get("violation_kh", t.get("violation")) for t in totals)
        print(f"| {label} | {med:.2f} ({q1:.2f} to {q3:.2f}) | {min(rs):.2f} | {cost:.2f} | {violation:.3f} |")
    test = stats.mann_whitney(returns["cooling"], returns["fmu"])
    print(f"\nMann-Whitney, FMU against tcrl-cooling: p = {test['p']:.2f}, "
          f"P(FMU run above a tcrl-cooling run) = {test['p_y_above_x']:.2f}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin-dir", default=f"{ROOT}/build/bin")
    p.add_argument("--fmu-dir", default=f"{ROOT}/build/fmu")
    p.add_argument("--speed", action="store_true")
    p.add_argument("--learning", action="store_true")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--steps", type=int, default=9600)
    p.add_argument("--seeds", default="101-110")
    p.add_argument("--eval-episodes", type=int, default=10)
    args = p.parse_args()
    if not (args.speed or args.learning):
        p.error("choose --speed, --learning or both")
    server, endpoint = start_server(args.bin_dir)
    try:
        if args.speed:
            speed(args, endpoint)
        if args.learning:
            learning(args, endpoint)
    finally:
        server.terminate()
        server.wait(timeout=30)


if __name__ == "__main__":
    main()
