#!/usr/bin/python3
"""What keeping the best validated policy is worth (--keep-best): each seed
trains once with --keep-best; the run's own summary gives the kept policy's evaluation, and
a second run of the same seed without it gives the final policy's (training is the same
in both: validation learns nothing and draws nothing from training's generators). Both
evaluate on the same greedy episodes. Prints, per env, how many seeds reach the target and
the medians, and a paired Wilcoxon test of kept against final. Finished runs are kept in
--runs (default build/keep-best-runs) and skipped on a rerun. With --via server the env
clients train through tcrl-server (a server per run, --learner sync by default, so the pair's
training is the same too): the session keeps the best from its evaluation rounds and the
evaluation acts with it after the rollback.

  bench/keep_best.py                                  # cart-pole and pendulum, seeds 101-130, in process
  bench/keep_best.py --envs cartpole --via server     # the same through tcrl-server sessions
  bench/keep_best.py --envs cartpole --seeds 101-110 --every 10 --validation-episodes 5
"""
import argparse
import os
import statistics
import sys

import runs
import stats

# (algo, training steps, evaluation episodes, the evaluation mean that counts as a success)
SETUPS = {"cartpole": ("tc-dqn", 50000, 10, 475.0), "pendulum": ("tc-ddpg", 20000, 100, -200.0)}


def spec(env, seed, flags, via, learner):
    algo, steps, episodes, _ = SETUPS[env]
    return runs.RunSpec(env, algo, seed, steps, via=via, learner=learner, eval_episodes=episodes, flags=tuple(flags))


def paired(test):
    """The paired test's line: p, the rank-biserial r and what it says of "kept is better"."""
    if test["p"] is None:
        return f"{test['n_nonzero']} seeds differ: no test"
    return (f"p {test['p']:.2g}, r {test['r']:+.2f} over {test['n_nonzero']} differing seeds: "
            f"better {stats.verdict(test, 'higher')}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", default="101-130")
    p.add_argument("--envs", default="cartpole,pendulum")
    p.add_argument("--every", type=int, default=10, help="--keep-best N: validate every N training episodes")
    p.add_argument("--validation-episodes", type=int, default=5)
    p.add_argument("--via", choices=["process", "server"], default="process",
                   help="process: tcrl-train; server: the env clients through a tcrl-server session")
    p.add_argument("--learner", choices=["sync", "async"], default="sync", help="the server's learner (--via server)")
    p.add_argument("--jobs", type=int, default=os.cpu_count())
    p.add_argument("--runs", default=os.path.join(runs.BIN_DEFAULT, "..", "keep-best-runs"),
                   help="finished runs are kept here and skipped on a rerun")
    p.add_argument("--bin", default=runs.BIN_DEFAULT)
    args = p.parse_args()
    seeds = runs.seeds_of(args.seeds)
    envs = args.envs.split(",")
    keep = ["--keep-best", str(args.every), "--validation-episodes", str(args.validation_episodes)]
    specs = {(env, seed, kept): spec(env, seed, keep if kept else [], args.via, args.learner)
             for env in envs for seed in seeds for kept in (False, True)}
    records = runs.RunPool(args.runs, args.bin, args.jobs).run(specs.values())
    summary = {key: record["summary"] for key, record in zip(specs, records)}
    via = "tcrl-train" if args.via == "process" else f"through tcrl-server --learner {args.learner}"
    print(f"seeds {args.seeds}; --keep-best {args.every} --validation-episodes {args.validation_episodes}; {via}\n")
    print("| env | policy | eval median | worst | seeds at the target | kept at episode (median) | paired test |")
    print("|---|---|---|---|---|---|---|")
    for env in envs:
        _, _, _, target = SETUPS[env]
        final = [summary[(env, s, False)] for s in seeds]
        kept = [summary[(env, s, True)] for s in seeds]
        for r, k in zip(final, kept):
            if r["returns"] != k["returns"] and not (args.via == "server" and args.learner == "async"):
                sys.exit(f"{env}: validation changed training's returns; the comparison does not hold")
        test = stats.paired_wilcoxon([r["eval_mean_return"] for r in final], [k["eval_mean_return"] for k in kept])
        for name, summaries in (("final", final), ("kept best", kept)):
            evals = sorted(s["eval_mean_return"] for s in summaries)
            at = statistics.median(s["kept_best"]["episode"] for s in summaries) if name == "kept best" else None
            print(f"| {env} | {name} | {statistics.median(evals):.1f} | {evals[0]:.1f} | "
                  f"{sum(e >= target for e in evals)}/{len(evals)} (>= {target:g}) | "
                  f"{'-' if at is None else f'{at:.0f}'} | "
                  f"{'-' if name == 'final' else paired(test)} |")


if __name__ == "__main__":
    main()
