#!/usr/bin/python3
"""The paper's experiment through tcrl-server: DQN against TC-DQN on cart-pole and DDPG
against TC-DDPG on pendulum over paired seeds, with the bundled C++ env clients, plus the
target-copy-period table, TC-DDPG's ablations and the paper preset; the paper's measures,
paired Wilcoxon signed-rank tests and a verdict per claim, written to OUT/paper.md with
its figures in OUT/paper/.

Every finished run is kept as JSON in OUT/paper/runs/, and a rerun skips it, so an
interrupted experiment resumes. A progress line goes to stderr.

  bench/paper/paper.py                       # 10 seeds (101-110), async learner, about 15 min on 2 cores
  bench/paper/paper.py --seeds 101-130 --sync-check
  bench/paper/paper.py --quick --out /tmp/q  # 2 seeds, short budgets: checks the driver works
  bench/paper/paper.py --from-summary bench/results/paper_summary.json --out /tmp/r  # recheck, no runs
"""
import argparse
import datetime
import os
import platform
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))  # bench/: runs, stats

import analysis  # noqa: E402
import experiment  # noqa: E402
import figures  # noqa: E402
import report  # noqa: E402
import runs  # noqa: E402
import summary  # noqa: E402

SUMMARY = "paper_summary.json"
RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "results")
SECTIONS = [("main", "The paper's two comparisons"),
            ("copy_period", "TC and the target-copy period (cart-pole, 2x2)"),
            ("ablation", "What TC-DDPG's defaults change, one at a time (pendulum)"),
            ("paper_preset", "The paper preset")]


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", default=None, help="paired seeds, e.g. 101-110 (default; --quick: 101-102)")
    p.add_argument("--learner", choices=["async", "sync"], default="async",
                   help="tcrl-server's learner for every table (default async, what users get)")
    p.add_argument("--sync-check", action="store_true",
                   help="also run the two main comparisons with the sync learner, in a table of their own")
    p.add_argument("--quick", action="store_true", help="2 seeds and short budgets, to check the driver")
    p.add_argument("--jobs", type=int, default=os.cpu_count(), help="runs at once (default: the core count)")
    p.add_argument("--out", default=RESULTS, help="where paper.md, paper/ and paper/runs/ go (default bench/results)")
    p.add_argument("--bin", default=runs.BIN_DEFAULT, help="the build's bin/ directory")
    p.add_argument("--from-summary", metavar="FILE",
                   help=f"run nothing: rebuild OUT/paper.md from a compact summary (bench/results/{SUMMARY}), "
                        "recomputing every test; the figures it links are the ones drawn with it")
    args = p.parse_args(argv)
    args.argv = argv
    try:
        args.seeds = runs.seeds_of(args.seeds or ("101-102" if args.quick else "101-110"))
    except ValueError as e:
        p.error(str(e))
    if len(args.seeds) < 2:
        p.error("--seeds needs at least 2 seeds to pair")
    return args


def run_comparisons(pool, comparisons, seeds, budgets, learner):
    """Runs what the comparisons need; returns {comparison name: (baseline records, treatment
    records)} and every record read."""
    needed = experiment.specs(comparisons, seeds, budgets, learner)
    kept = pool.run(needed)
    by_spec = dict(zip(needed, kept))
    return ({c.name: tuple([by_spec[experiment.spec_of(arm, c.env, s, budgets, learner)] for s in seeds]
                           for arm in (c.baseline, c.treatment))
             for c in comparisons}, kept)


def figures_of(c, measured, base_runs, treat_runs, fig_dir, suffix=""):
    """Draws comparison c's figures from its runs and measured figures; returns their names."""
    if c.env == "cartpole":
        names = figures.cartpole_curves(c, base_runs, treat_runs, fig_dir, suffix) if c.section == "main" else []
        t = measured["values"]["steps_to_solve"]
        return names + figures.paired_values(c, "env steps to the stop rule", t["baseline"], t["treatment"], fig_dir,
                                             "steps_to_solve" + suffix)
    names = figures.pendulum_curves(c, base_runs, treat_runs, measured["threshold"], fig_dir, suffix) \
        if c.section == "main" else []
    t = measured["values"]["last20"]
    return names + figures.paired_values(c, "mean return, last 20 episodes", t["baseline"], t["treatment"], fig_dir,
                                         "last20" + suffix)


def run_experiment(args, fig_dir):
    """Runs (or reads kept) runs, draws the figures and writes the compact summary; returns
    (meta, measured, sync_measured), the figures' names in meta["figures"]."""
    budgets = experiment.QUICK_BUDGETS if args.quick else experiment.BUDGETS
    pool = runs.RunPool(os.path.join(fig_dir, "runs"), args.bin, args.jobs)
    records, kept = run_comparisons(pool, experiment.COMPARISONS, args.seeds, budgets, args.learner)
    measured = {c.name: analysis.measure(c, *records[c.name]) for c in experiment.COMPARISONS}
    figure_names = {}
    for c in experiment.COMPARISONS:
        figure_names[c.name] = figures_of(c, measured[c.name], *records[c.name], fig_dir)
    sync_measured = {}
    if args.sync_check and args.learner != "sync":
        main_comparisons = [c for c in experiment.COMPARISONS if c.section == "main"]
        sync_records, sync_kept = run_comparisons(pool, main_comparisons, args.seeds, budgets, "sync")
        kept += sync_kept
        for c in main_comparisons:
            sync_measured[c.name] = analysis.measure(c, *sync_records[c.name])
            figure_names[c.name + "_sync"] = figures_of(c, sync_measured[c.name], *sync_records[c.name], fig_dir,
                                                        suffix="_sync")
    meta = {"command": "bench/paper/paper.py " + " ".join(args.argv), "date": datetime.date.today().isoformat(),
            "machine": f"{platform.node()} ({os.cpu_count()} cores, {platform.machine()})",
            "seeds": args.seeds, "budgets": budgets, "learner": args.learner, "jobs": args.jobs,
            "runs": len(kept), "run_s": sum(r["wall_s"] for r in kept), "figures": figure_names}
    summary.write(os.path.join(args.out, SUMMARY), meta, measured, sync_measured, kept)
    return meta, measured, sync_measured


def header(meta, minutes, rebuilt_from=None):
    seeds, budgets, jobs = meta["seeds"], meta["budgets"], meta["jobs"]
    if rebuilt_from:
        made = (f"Rebuilt by `bench/paper/paper.py --from-summary {rebuilt_from}` from the summary of "
                f"`{meta['command'].strip()}`, run on {meta['date']} on {meta['machine']}")
    else:
        made = f"Made by `{meta['command'].strip()}` on {meta['date']}, on {meta['machine']}"
    return (f"# The paper's experiment, measured\n\n"
            f"{made}. Its {meta['runs']} runs took {meta['run_s'] / 60:.0f} min of run time, {jobs} at a time, so "
            f"about {meta['run_s'] / 60 / jobs:.0f} min from scratch"
            + ("" if rebuilt_from else f"; this invocation took {minutes:.1f} min (runs kept in `paper/runs/` from "
                                       f"an earlier invocation are not run again)")
            + f". The per-seed figures every test reads, and each run's summary line, are in `{SUMMARY}`; "
              f"`bench/paper/paper.py --from-summary bench/results/{SUMMARY}` recomputes every test, "
              f"adjustment and verdict from them in seconds. bench/RESULTS.md reads these results against the "
              f"paper's claims and tcrl's defaults.\n\n"
              f"Every run goes through `tcrl-server` with the bundled C++ env clients (`tcrl-cartpole`, "
              f"`tcrl-pendulum`), one server per run, {jobs} at a time. Unless a section says otherwise, "
              f"the server uses the **{meta['learner']}** learner. Seeds: {seeds[0]}-{seeds[-1]} "
              f"({len(seeds)} pairs). Budgets: cart-pole {budgets['cartpole']} env steps, pendulum "
              f"{budgets['pendulum']}; greedy evaluation: 10 episodes after training.\n\n"
            + report.OPEN_QUESTIONS.format(n=len(seeds), seeds=f"{seeds[0]}-{seeds[-1]}",
                                           cartpole_budget=budgets["cartpole"], pendulum_budget=budgets["pendulum"],
                                           pendulum_episodes=budgets["pendulum"] // 200))


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    t_start = time.monotonic()
    fig_dir = os.path.join(args.out, "paper")
    os.makedirs(fig_dir, exist_ok=True)
    if args.from_summary:
        try:
            meta, measured, sync_measured = summary.load(args.from_summary, experiment.COMPARISONS)
        except (OSError, ValueError, KeyError) as e:
            sys.exit(f"paper.py: cannot read the summary: {e}")
    else:
        meta, measured, sync_measured = run_experiment(args, fig_dir)

    results = {c.name: analysis.analyse_measured(c, measured[c.name]) for c in experiment.COMPARISONS}
    analysis.adjust_for_multiple_tests(list(results.values()))
    sync_results = [analysis.analyse_measured(c, sync_measured[c.name])
                    for c in experiment.COMPARISONS if c.name in sync_measured]
    analysis.adjust_for_multiple_tests(sync_results)  # a family of its own: a check, not more claims
    figure_names = meta["figures"]

    sections = []
    for key, title in SECTIONS:
        parts = [f"## {title}\n"]
        for c in (c for c in experiment.COMPARISONS if c.section == key):
            parts.append(report.comparison_section(results[c.name], figure_names.get(c.name, []), level="###"))
        sections.append("\n".join(parts))
    if sync_results:
        sections.append("## The main comparisons with the sync learner\n\nThe same seeds and budgets with "
                        "`tcrl-server --learner sync` (every transition learned before its reply; exactly "
                        "repeatable, and equal to `tcrl-train`).\n\n"
                        + "\n".join(report.comparison_section(r, figure_names.get(r["comparison"].name + "_sync", []),
                                                              level="###") for r in sync_results))

    minutes = (time.monotonic() - t_start) / 60
    text = (header(meta, minutes, args.from_summary)
            + "\n" + report.headline([results[name] for name in experiment.HEADLINE])
            + "\n## Verdicts\n\n" + report.verdict_table(list(results.values())) + "\n")
    path = os.path.normpath(os.path.join(args.out, "paper.md"))
    report.write(path, text, sections)
    print(f"wrote {path} ({minutes:.1f} min)")


if __name__ == "__main__":
    main()
