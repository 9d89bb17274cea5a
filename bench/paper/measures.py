"""The paper's measures, computed from run records (bench/runs.py).

Cart-pole (the paper's Figures 3-6): the return of each episode against env steps (best
and average case), the standard deviation across runs, and the steps until the stop rule.
Pendulum (Figures 8-12), per 200-step episode: how many step rewards lie above the
average, the maximum and median step reward, the standard deviation of the step rewards,
and the accumulated reward (the return).
"""
import warnings

import numpy as np


def steps_to_solve(record):
    """Env steps until the stop rule held; an unsolved run counts as its whole budget."""
    s = record["summary"]
    return s["solved_at_step"] if s["solved"] else s["steps"]


def solved(record):
    return bool(record["summary"]["solved"])


def mean_last_returns(record, n=20):
    returns = [e["return"] for e in record["episodes"]]
    return float(np.mean(returns[-n:]))


def eval_mean(record):
    return float(record["summary"]["eval_mean_return"])


def return_by_step(record, grid):
    """At each env step of grid, the return of the last episode finished by then (NaN
    before the first)."""
    ends = np.array([e["step"] for e in record["episodes"]], dtype=float)
    returns = np.array([e["return"] for e in record["episodes"]], dtype=float)
    index = np.searchsorted(ends, grid, side="right") - 1
    out = np.full(len(grid), np.nan)
    out[index >= 0] = returns[index[index >= 0]]
    return out


def step_rewards(record):
    """Episodes x steps array of the step rewards (pendulum episodes all last 200 steps)."""
    return np.array([e["rewards"] for e in record["episodes"]], dtype=float)


def pooled_mean_reward(records):
    """The average step reward over every step of records: the 'average' that 'above-average
    rewards' are counted against, one threshold for both arms of a comparison."""
    return float(np.mean(np.concatenate([step_rewards(r).ravel() for r in records])))


def per_episode(record, threshold):
    """Per episode: above-average count, maximum, median and standard deviation of the step
    rewards, and the return."""
    r = step_rewards(record)
    return {
        "above_average": (r > threshold).sum(axis=1).astype(float),
        "max_reward": r.max(axis=1),
        "median_reward": np.median(r, axis=1),
        "reward_std": r.std(axis=1),
        "return": r.sum(axis=1),
    }


def across_runs(curves):
    """Mean and standard deviation at each point of equal-length curves (rows), ignoring
    NaN (a point no run has reached yet stays NaN)."""
    a = np.array(curves, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return {"mean": np.nanmean(a, axis=0), "std": np.nanstd(a, axis=0)}
