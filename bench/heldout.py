#!/usr/bin/python3
"""Do tcrl's defaults hold on seeds nobody tuned on? Runs TC-DQN on cart-pole (until the
stop rule, 50 000-step budget) and TC-DDPG on pendulum (20 000 steps) over the held-out
seeds, in process (tcrl-train) and through tcrl-server with the bundled env clients, and
prints Markdown tables: the distribution over seeds against the targets, and a
Mann-Whitney U test of in-process against through-the-server.

  bench/heldout.py                      # seeds 101-130, async learner, about 8 min on 2 cores
  bench/heldout.py --seeds 1-30         # the tuning seeds
  bench/heldout.py --learner sync --runs /tmp/heldout-sync

Finished runs are kept in --runs (default build/heldout-runs) and skipped on a rerun.
"""
import argparse
import os
import sys

import runs
import stats

TARGETS = {
    "cartpole": "solves within 50 000 steps on at least 29 of 30 seeds, median steps to solve at most 25 000",
    "pendulum": "a last-10 mean of at least -200 on every seed, greedy eval median at least -150",
}


# Pendulum's return depends much on where an episode starts (its sd is about 80 for a good
# policy), so a 10-episode eval mean has an sd of about 26 from the starts alone. Pendulum
# runs evaluate 100 episodes; the first 10 of them are exactly the default 10-episode eval.
EVAL_EPISODES = {"cartpole": 10, "pendulum": 100}


def spec(env, seed, via, learner):
    if env == "cartpole":
        return runs.RunSpec("cartpole", "tc-dqn", seed, 50000, until_solved=True, via=via, learner=learner,
                            eval_episodes=EVAL_EPISODES[env])
    return runs.RunSpec("pendulum", "tc-ddpg", seed, 20000, via=via, learner=learner,
                        eval_episodes=EVAL_EPISODES[env])


def eval_of_first(record, n):
    returns = record["summary"]["eval_returns"][:n]
    return sum(returns) / len(returns)


def compared(env):
    """(name, per-record figure) of the figures whose distributions in process and through
    the server are compared; unsolved cart-pole runs rank above every solved one."""
    if env == "cartpole":
        return [("steps to solve", lambda r: r["summary"]["solved_at_step"] if r["summary"]["solved"] else 10 ** 9)]
    return [("final last-10 mean return", lambda r: r["summary"]["final_mean_return"]),
            ("greedy eval mean over 100 episodes", lambda r: r["summary"]["eval_mean_return"])]


def describe(env, records):
    s = [r["summary"] for r in records]
    n = len(s)
    if env == "cartpole":
        steps = sorted(x["solved_at_step"] if x["solved"] else 50000 for x in s)
        lo, mid, hi = stats.quartiles(steps)
        solved = sum(x["solved"] for x in s)
        return (f"solved {solved}/{n}; steps to solve (unsolved: 50 000) median {mid:.0f}, "
                f"quartiles {lo:.0f}-{hi:.0f}, worst {steps[-1]}; eval 500 on "
                f"{sum(x['eval_mean_return'] >= 500 for x in s)}/{n}")
    final = sorted(x["final_mean_return"] for x in s)
    eval10 = sorted(eval_of_first(r, 10) for r in records)
    eval100 = sorted(x["eval_mean_return"] for x in s)
    return (f"reached a last-10 mean >= -200 within the budget on {sum(x['solved'] for x in s)}/{n}; "
            f"final last-10 mean >= -200 on {sum(f >= -200 for f in final)}/{n} (worst {final[0]:.1f}, median "
            f"{stats.quartiles(final)[1]:.1f}); greedy eval over 10 episodes: median {stats.quartiles(eval10)[1]:.1f} "
            f"(worst {eval10[0]:.1f}); over 100 episodes: median {stats.quartiles(eval100)[1]:.1f} "
            f"(worst {eval100[0]:.1f}, best {eval100[-1]:.1f})")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", default="101-130")
    p.add_argument("--learner", choices=["async", "sync"], default="async")
    p.add_argument("--envs", default="cartpole,pendulum")
    p.add_argument("--jobs", type=int, default=os.cpu_count())
    p.add_argument("--runs", default=os.path.join(runs.BIN_DEFAULT, "..", "heldout-runs"))
    p.add_argument("--bin", default=runs.BIN_DEFAULT)
    args = p.parse_args()
    try:
        seeds = runs.seeds_of(args.seeds)
    except ValueError as e:
        p.error(str(e))
    pool = runs.RunPool(args.runs, args.bin, args.jobs)

    print(f"Seeds {args.seeds}; through the server: {args.learner} learner.\n")
    for env in args.envs.split(","):
        by_via = {via: pool.run([spec(env, s, via, args.learner) for s in seeds]) for via in ("process", "server")}
        print(f"### {env}: target {TARGETS[env]}\n")
        print("| via | result |\n|---|---|")
        for via, records in by_via.items():
            print(f"| {via} | {describe(env, records)} |")
        for name, figure in compared(env):
            test = stats.mann_whitney([figure(r) for r in by_via["process"]], [figure(r) for r in by_via["server"]])
            print(f"\nMann-Whitney U on {name}, in process against through the server: U = {test['u']:.0f}, "
                  f"p = {test['p']:.3f}; P(server > process) = {test['p_y_above_x']:.2f}.")
        print()
        sys.stdout.flush()


if __name__ == "__main__":
    main()
