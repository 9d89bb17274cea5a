#!/usr/bin/python3
"""The cooling-plant benchmark (envs/COOLING.md): every algorithm against the rule-based
baseline on the same seeds, with tcrl-train (in process; the same agents the server runs).

Each run trains for --steps env steps, then runs --eval-episodes greedy days from the
seed's evaluation starts, the days the baseline runs too; a run beats the baseline when its
mean greedy return is higher on that seed. Prints a table (markdown) of, per variant: how
many seeds beat the baseline, the median return, energy (kWh/day), cost (EUR/day), comfort
violation (K.h/day) and wall time; --json writes every run.

    bench/cooling.py --seeds 101-110 [--steps 20000] [--jobs 2] [--bin build/bin]
"""
import argparse
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys

VARIANTS = [  # (label, env, algo, extra settings)
    ("tc-hybrid", "cooling", "tc-hybrid", []),
    ("hybrid", "cooling", "hybrid", []),
    ("tc-hybrid, unconditioned", "cooling", "tc-hybrid", ["condition_on_discrete=false"]),
    ("tc-dqn, valves fixed", "cooling-setpoint", "tc-dqn", []),
    ("tc-ddpg, set-point fixed", "cooling-valves", "tc-ddpg", []),
]


def seeds_of(text):
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def run(binary, env, algo, seed, steps, episodes, settings, baseline=False):
    cmd = [binary, "--env", env, "--seed", str(seed), "--steps", str(steps), "--eval-episodes", str(episodes),
           "--json", "--quiet"]
    cmd += ["--baseline"] if baseline else ["--algo", algo] + [x for s in settings for x in ("--set", s)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    summary = json.loads(done.stdout.strip().splitlines()[-1])["summary"]
    totals = summary.get("eval_totals", {})
    return {"return": summary["eval_mean_return"], "energy_kwh": totals.get("energy_kwh"), "cost": totals.get("cost"),
            "violation_kh": totals.get("violation_kh"), "wall_s": summary["wall_s"]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="101-110", help="seeds, as 101-110 or 1,2,5 (default: the held-out 101-110)")
    parser.add_argument("--steps", type=int, default=20000, help="training env steps per run (default 20000)")
    parser.add_argument("--eval-episodes", type=int, default=5, help="greedy days per run (default 5)")
    parser.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    parser.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "build", "bin"))
    parser.add_argument("--json", help="write every run to this file")
    args = parser.parse_args()
    binary = os.path.join(args.bin, "tcrl-train")
    seeds = seeds_of(args.seeds)
    jobs = {}
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for seed in seeds:
            jobs[("baseline", seed)] = pool.submit(run, binary, "cooling", "", seed, 1, args.eval_episodes, [], True)
            for label, env, algo, settings in VARIANTS:
                jobs[(label, seed)] = pool.submit(run, binary, env, algo, seed, args.steps, args.eval_episodes, settings)
        done = 0
        for future in concurrent.futures.as_completed(jobs.values()):
            future.result()
            done += 1
            print(f"\r{done}/{len(jobs)} runs", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    results = {key: future.result() for key, future in jobs.items()}
    print(f"seeds {args.seeds}, {args.steps} training steps, {args.eval_episodes} greedy days per seed\n")
    print("| controller | beats baseline | median return | energy kWh/day | cost EUR/day | violation K.h/day | wall s |")
    print("|---|---|---|---|---|---|---|")
    for label in ["baseline"] + [v[0] for v in VARIANTS]:
        rows = [results[(label, s)] for s in seeds]
        wins = sum(results[(label, s)]["return"] > results[("baseline", s)]["return"] for s in seeds)
        med = lambda key: statistics.median(r[key] for r in rows)
        beats = "-" if label == "baseline" else f"{wins}/{len(seeds)}"
        print(f"| {label} | {beats} | {med('return'):.1f} | {med('energy_kwh'):.0f} | {med('cost'):.1f} | "
              f"{med('violation_kh'):.2f} | {med('wall_s'):.1f} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({f"{label}/{seed}": r for (label, seed), r in results.items()}, f, indent=1)


if __name__ == "__main__":
    main()
