#!/usr/bin/python3
"""Runs tcrl-train over several seeds and reports medians of the summary figures.

Usage: bench/learning.py --env cartpole --algo tc-dqn [--seeds 1-5] [--steps N]
       [--until-solved] [--eval-episodes N] [--jobs 1] [--set key=value ...] [--bin build/bin]
Prints one line per seed and a median line; --json writes all summaries as JSON lines.
Runs sequentially by default so wall times are not inflated by a neighbour.
"""
import argparse
import concurrent.futures
import json
import statistics
import sys

import runs


def run(args, seed):
    spec = runs.RunSpec(env=args.env, algo=args.algo, seed=seed, steps=args.steps or (50000 if args.env == "cartpole"
                                                                                     else 20000),
                        settings=tuple(args.set or ()), until_solved=args.until_solved, via="process",
                        eval_episodes=10 if args.eval_episodes is None else args.eval_episodes)
    try:
        return runs.run_one(spec, args.bin)["summary"]
    except runs.RunFailed as e:
        sys.exit(f"learning.py: seed {seed}: {e}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="cartpole")
    p.add_argument("--algo", default="tc-dqn")
    p.add_argument("--seeds", default="1-5")
    p.add_argument("--steps", type=int, default=0)
    p.add_argument("--until-solved", action="store_true")
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--eval-episodes", type=int, help="greedy episodes after training (tcrl-train's default: 10)")
    p.add_argument("--set", action="append")
    p.add_argument("--bin", default=runs.BIN_DEFAULT)
    p.add_argument("--json", help="file to write every summary to")
    args = p.parse_args()

    try:
        seeds = runs.seeds_of(args.seeds)
    except ValueError as e:
        p.error(str(e))
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        summaries = list(pool.map(lambda s: run(args, s), seeds))
    keys = ["solved_at_step", "wall_s", "final_mean_return", "eval_mean_return", "gradient_steps_per_s"]
    for s in summaries:
        print(f"seed {s['seed']:>3}: " + "  ".join(f"{k} {s[k] if not isinstance(s[k], float) else round(s[k], 2)}"
                                               for k in keys) + f"  steps {s['steps']}")

    def median(key, missing=None):
        values = [s[key] if s[key] is not None else missing for s in summaries]
        values = [v for v in values if v is not None]
        return statistics.median(values) if values else None

    solved = sum(1 for s in summaries if s["solved"])
    # an unsolved run counts as its whole budget (a lower bound on its steps to solve)
    print(f"median over {len(summaries)} seeds ({args.env} {args.algo} {' '.join(args.set or [])}): "
          f"solved {solved}/{len(summaries)}  "
          f"steps_to_solve {median('solved_at_step', max(s['steps'] for s in summaries))}  "
          f"wall_s {round(median('wall_s'), 2)}  final_mean_return {round(median('final_mean_return'), 1)}  "
          f"eval_mean_return {round(median('eval_mean_return'), 1)}  "
          f"gradient_steps_per_s {round(median('gradient_steps_per_s'))}")
    if args.json:
        with open(args.json, "w") as f:
            for s in summaries:
                f.write(json.dumps(s) + "\n")


if __name__ == "__main__":
    main()
