"""Each comparison's numbers: per-seed measures of both arms, paired Wilcoxon tests of the
ones the paper's claims rest on, and a verdict per test."""
import numpy as np

import measures
import stats

# (key, label, which way is better, how to compute it from a record, whether the verdicts
# table lists it: the measures the claims are judged by)
CARTPOLE_TESTS = [
    ("steps_to_solve", "env steps to the stop rule (unsolved: the budget)", "lower", measures.steps_to_solve, True),
    ("eval", "greedy eval mean return after the whole budget", "higher", measures.eval_mean, True),
]
PENDULUM_TESTS = [
    ("last20", "mean return of the last 20 episodes", "higher", lambda r: measures.mean_last_returns(r, 20), True),
    ("eval", "greedy eval mean return", "higher", measures.eval_mean, True),
]
# Per-episode paper measures, averaged over a run's episodes (pendulum).
PENDULUM_EPISODE_MEASURES = [
    ("above_average", "above-average step rewards per episode", "higher"),
    ("max_reward", "maximum step reward per episode", "higher"),
    ("median_reward", "median step reward per episode", "higher"),
    ("reward_std", "sd of the step rewards per episode", None),
]


def _tested(label, better, base_values, treat_values, primary=False):
    test = stats.paired_wilcoxon(base_values, treat_values)
    return {"label": label, "better": better, "baseline": list(base_values), "treatment": list(treat_values),
            "test": test, "verdict": stats.verdict(test, better) if better else "descriptive", "primary": primary}


def adjust_for_multiple_tests(results):
    """Holm's correction over every test of every comparison in results (the report's whole
    family): each test gains holm_p, and its verdict reads holm_p."""
    tests = [t for result in results for t in result["tests"].values()]
    for t, adjusted in zip(tests, stats.holm([t["test"]["p"] for t in tests])):
        t["test"]["holm_p"] = adjusted
        if t["better"]:
            t["verdict"] = stats.verdict(t["test"], t["better"], p_key="holm_p")
            t["verdict_unadjusted"] = stats.verdict(t["test"], t["better"])


def measure(comparison, base_runs, treat_runs):
    """Every per-seed figure the comparison's tests and arm tables need, from its runs
    (base_runs[i] and treat_runs[i] share a seed): plain numbers, so the report can be
    rebuilt from them alone (bench/paper/summary.py)."""
    seeds = [r["summary"]["seed"] for r in base_runs]
    if seeds != [r["summary"]["seed"] for r in treat_runs]:
        raise ValueError(f"{comparison.name}: the arms' seeds are not paired")
    out = {"seeds": seeds, "arms": {}, "values": {}}
    for key, runs in (("baseline", base_runs), ("treatment", treat_runs)):
        out["arms"][key] = {"solved": sum(measures.solved(r) for r in runs), "n": len(runs),
                            "config": runs[0]["summary"].get("config", {})}
    if comparison.env == "cartpole":
        for key, _, _, f, _ in CARTPOLE_TESTS:
            out["values"][key] = {"baseline": [f(r) for r in base_runs], "treatment": [f(r) for r in treat_runs]}
        grid = np.linspace(0, base_runs[0]["summary"]["steps"], 201)
        for key, runs in (("baseline", base_runs), ("treatment", treat_runs)):
            sd = measures.across_runs([measures.return_by_step(r, grid) for r in runs])["std"]
            out["arms"][key]["mean_sd_across_seeds"] = float(np.nanmean(sd))
    else:
        threshold = measures.pooled_mean_reward(base_runs + treat_runs)
        out["threshold"] = threshold
        for key, _, _, f, _ in PENDULUM_TESTS:
            out["values"][key] = {"baseline": [f(r) for r in base_runs], "treatment": [f(r) for r in treat_runs]}
        for key, _, _ in PENDULUM_EPISODE_MEASURES:
            out["values"][key] = {arm: [float(np.mean(measures.per_episode(r, threshold)[key])) for r in runs]
                                  for arm, runs in (("baseline", base_runs), ("treatment", treat_runs))}
        for key, runs in (("baseline", base_runs), ("treatment", treat_runs)):
            returns = [measures.per_episode(r, threshold)["return"] for r in runs]
            n = min(len(x) for x in returns)
            out["arms"][key]["mean_sd_across_seeds"] = float(np.mean(np.std([x[:n] for x in returns], axis=0)))
    return out


def tests_of(env):
    """(key, label, which way is better or None, whether the verdicts table lists it) of
    every test a comparison on env runs, in the report's order."""
    if env == "cartpole":
        return [(key, label, better, primary) for key, label, better, _, primary in CARTPOLE_TESTS]
    return ([(key, label, better, primary) for key, label, better, _, primary in PENDULUM_TESTS]
            + [(key, label, better, False) for key, label, better in PENDULUM_EPISODE_MEASURES])


def analyse_measured(comparison, measured):
    """The comparison's tests over measured (what measure returns): one paired Wilcoxon
    test per figure, with a verdict each."""
    out = {"comparison": comparison, "seeds": measured["seeds"], "arms": measured["arms"], "tests": {}}
    if "threshold" in measured:
        out["threshold"] = measured["threshold"]
    for key, label, better, primary in tests_of(comparison.env):
        v = measured["values"][key]
        out["tests"][key] = _tested(label, better, v["baseline"], v["treatment"], primary)
    return out

