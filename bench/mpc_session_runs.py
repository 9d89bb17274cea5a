#!/usr/bin/python3
"""Runs the mpc session algorithm from nothing on a bundled building plant (cooling, or heating
with --plant heating) through tcrl-train (the
same learning core a server session runs), one run per seed and budget, and writes one JSON
line per run: the held-out evaluation days' mean return and comfort violation, the training
days' (the first week's and all of them), and the planner's time per decision (the training
acts after the random warm-up). The
lines are what bench/planner_table.py reads.

    /usr/bin/python3 bench/mpc_session_runs.py --days 14 --seeds 101-110 > runs.jsonl
    options: --jobs 2 (parallel runs), --set key=value (repeatable, passed to tcrl-train),
             --preset building-15min, --eval-days 5, --bin build/bin,
             --identify-days D --identify-perturbation P (safe identification: the tuned rule of
             bench/results/PLANT_rules.json, perturbed, drives the first D days; they count in --days),
             --incumbent-candidate preset|on|off (whether the planner weighs the incumbent's action at
             every step; the preset: on the heat pump), --incumbent rule|baseline (default rule),
             --plant cooling|heating (default cooling)
"""
import argparse
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys

STEPS_PER_DAY = 96


def seeds_of(text):
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def tuned_rule(plant):
    """The plant's tuned rule's parameters as bench/results/PLANT_rules.json holds them, in order."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", f"{plant}_rules.json")
    with open(path) as f:
        return list(json.load(f)["rules"][plant]["parameters"].values())


def run(args, seed):
    command = [os.path.join(args.bin, "tcrl-train"), "--env", args.plant, "--algo", "mpc", "--preset", args.preset,
               "--steps", str(args.days * STEPS_PER_DAY), "--seed", str(seed), "--eval-episodes", str(args.eval_days),
               "--keep-best", "0", "--json", "--quiet"]
    for setting in args.set:
        command += ["--set", setting]
    if args.identify_days:
        command += ["--identify", str(args.identify_days * STEPS_PER_DAY), "--identify-perturbation",
                    str(args.identify_perturbation)]
    if args.incumbent_candidate == "on":
        command += ["--incumbent-candidate"]
    elif args.incumbent_candidate == "off":
        command += ["--no-incumbent-candidate"]
    # tcrl-train's preset weighs the incumbent's action on the heat pump.
    weighed = args.incumbent_candidate == "on" or (args.incumbent_candidate == "preset" and args.plant == "heating")
    if args.incumbent == "rule" and (args.identify_days or weighed):
        command += ["--rule", ",".join(str(v) for v in tuned_rule(args.plant))]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"mpc_session_runs: seed {seed}: {' '.join(command)} failed: {done.stderr[-2000:]}")
    lines = [json.loads(line) for line in done.stdout.splitlines() if line.strip()]
    summary = lines[-1]["summary"]
    days = [line for line in lines if "episode" in line]
    week = days[:7]
    return {"seed": seed, "plant": args.plant, "days": args.days, "eval_days": args.eval_days, "model": "mpc session",
            "return": summary["eval_mean_return"], "violation_kh": summary["eval_totals"]["violation_kh"],
            "training_days": {"return": statistics.mean(d["return"] for d in days),
                              "violation_kh": statistics.mean(d["totals"]["violation_kh"] for d in days),
                              "first_week_return": statistics.mean(d["return"] for d in week),
                              "first_week_violation_kh": statistics.mean(d["totals"]["violation_kh"] for d in week),
                              "worst_day_violation_kh": max(d["totals"]["violation_kh"] for d in days)},
            "plan_ms_median": summary["act_ms"]["median"], "plan_ms_p99": summary["act_ms"]["p99"],
            "settings": args.set, "preset": args.preset, "wall_s": summary["wall_s"],
            "incumbent_candidate": args.incumbent_candidate, "incumbent": args.incumbent,
            "identification": summary.get("identification"),
            "model_rmse": summary.get("model_rmse"), "model_horizon_error": summary.get("model_horizon_error")}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--plant", choices=["cooling", "heating"], default="cooling",
                        help="the bundled plant, its whole (hybrid) variant (default cooling)")
    parser.add_argument("--days", type=int, required=True, help="simulated days of plant data (training budget)")
    parser.add_argument("--seeds", default="101-110", help="seeds, as 101-110 or 1,2,5 (default: the held-out 101-110)")
    parser.add_argument("--eval-days", type=int, default=5, help="greedy evaluation days after training (default 5)")
    parser.add_argument("--preset", default="building-15min", help="tcrl-train --preset (default building-15min)")
    parser.add_argument("--set", action="append", default=[], help="an agent setting key=value for tcrl-train")
    parser.add_argument("--identify-days", type=int, default=0,
                        help="safe identification: the tuned rule, perturbed, drives the first this many days")
    parser.add_argument("--identify-perturbation", type=float, default=0.1,
                        help="tcrl-train --identify-perturbation (default 0.1)")
    parser.add_argument("--incumbent-candidate", choices=("preset", "on", "off"), default="preset",
                        help="whether the planner weighs the incumbent's action: tcrl-train's preset (on for the "
                             "heat pump), --incumbent-candidate or --no-incumbent-candidate (default preset)")
    parser.add_argument("--incumbent", choices=("rule", "baseline"), default="rule",
                        help="the incumbent of identification and the candidate: the tuned rule (--rule) or the "
                             "env's simple baseline (default rule)")
    parser.add_argument("--jobs", type=int, default=2, help="runs at once (default 2)")
    parser.add_argument("--bin", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "bin"),
                        help="where tcrl-train is (default build/bin)")
    args = parser.parse_args()
    if args.days < 1 or args.eval_days < 1:
        sys.exit("mpc_session_runs: --days and --eval-days must be at least 1")
    if not 0 <= args.identify_days < args.days:
        sys.exit("mpc_session_runs: --identify-days must be at least 0 and fewer than --days")
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for line in pool.map(lambda s: run(args, s), seeds_of(args.seeds)):
            print(json.dumps(line), flush=True)
            print(f"seed {line['seed']}: {line['return']:.2f} per day", file=sys.stderr)


if __name__ == "__main__":
    main()
