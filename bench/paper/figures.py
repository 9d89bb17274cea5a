"""The report's figures (matplotlib, PNG): learning curves as a mean with a band across
seeds, as in the paper's Figures 3-12, and the per-seed pairs behind each test."""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import measures  # noqa: E402

COLOURS = {"baseline": "tab:blue", "treatment": "tab:red"}


def _save(fig, path, top=1.0):
    fig.tight_layout(rect=(0, 0, 1, top))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return os.path.basename(path)


def _band(ax, x, rows, colour, label):
    s = measures.across_runs(rows)
    ax.plot(x, s["mean"], color=colour, label=f"{label} (mean)")
    ax.fill_between(x, s["mean"] - s["std"], s["mean"] + s["std"], color=colour, alpha=0.2,
                    label=f"{label} (± 1 sd across seeds)")


def cartpole_curves(comparison, base_runs, treat_runs, out_dir, suffix=""):
    """Best case, average case and the standard deviation across seeds, against env steps.
    Returns the figure file names (suffix tells apart another learner's figures)."""
    budget = base_runs[0]["summary"]["steps"]
    grid = np.linspace(0, budget, 201)
    names = []
    arms = [("baseline", comparison.baseline.label, base_runs), ("treatment", comparison.treatment.label, treat_runs)]

    fig, ax = plt.subplots(figsize=(7, 4))
    for key, label, records in arms:
        best = min(records, key=measures.steps_to_solve)
        ax.plot(grid, measures.return_by_step(best, grid), color=COLOURS[key],
                label=f"{label}, seed {best['summary']['seed']}")
    ax.set(title=f"{comparison.title}: best case (fewest steps to the stop rule)", xlabel="env step",
           ylabel="episode return")
    ax.legend()
    names.append(_save(fig, os.path.join(out_dir, f"{comparison.name}_best_case{suffix}.png")))

    fig, ax = plt.subplots(figsize=(7, 4))
    for key, label, records in arms:
        _band(ax, grid, [measures.return_by_step(r, grid) for r in records], COLOURS[key], label)
    ax.set(title=f"{comparison.title}: average case ({len(base_runs)} seeds)", xlabel="env step",
           ylabel="episode return")
    ax.legend(fontsize=8)
    names.append(_save(fig, os.path.join(out_dir, f"{comparison.name}_average_case{suffix}.png")))

    fig, ax = plt.subplots(figsize=(7, 4))
    for key, label, records in arms:
        ax.plot(grid, measures.across_runs([measures.return_by_step(r, grid) for r in records])["std"],
                color=COLOURS[key], label=label)
    ax.set(title=f"{comparison.title}: standard deviation across seeds", xlabel="env step",
           ylabel="sd of the episode return")
    ax.legend()
    names.append(_save(fig, os.path.join(out_dir, f"{comparison.name}_std{suffix}.png")))
    return names


def pendulum_curves(comparison, base_runs, treat_runs, threshold, out_dir, suffix=""):
    """One figure per paper measure, per episode, mean and band across seeds."""
    panels = [("above_average", f"step rewards above the average ({threshold:.2f}) per 200-step episode"),
              ("max_reward", "maximum step reward per episode"),
              ("median_reward", "median step reward per episode"),
              ("reward_std", "standard deviation of the step rewards per episode"),
              ("return", "accumulated reward per episode (the return)")]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 3 * len(panels)), sharex=True)
    for ax, (key, title) in zip(axes, panels):
        for arm_key, arm, records in (("baseline", comparison.baseline, base_runs),
                                      ("treatment", comparison.treatment, treat_runs)):
            rows = [measures.per_episode(r, threshold)[key] for r in records]
            n = min(len(row) for row in rows)
            _band(ax, np.arange(1, n + 1), [row[:n] for row in rows], COLOURS[arm_key], arm.label)
        ax.set(title=title, ylabel=key.replace("_", " "))
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("episode")
    fig.suptitle(f"{comparison.title} ({len(base_runs)} seeds)")
    return [_save(fig, os.path.join(out_dir, f"{comparison.name}_measures{suffix}.png"), top=0.98)]


def paired_values(comparison, measure_label, baseline, treatment, out_dir, suffix):
    """Each seed's baseline and treatment value joined by a line (the pairs a Wilcoxon test ranks)."""
    fig, ax = plt.subplots(figsize=(4.5, 4))
    for a, b in zip(baseline, treatment):
        ax.plot([0, 1], [a, b], color="grey", alpha=0.5)
    ax.scatter(np.zeros(len(baseline)), baseline, color=COLOURS["baseline"], zorder=3)
    ax.scatter(np.ones(len(treatment)), treatment, color=COLOURS["treatment"], zorder=3)
    ax.set_xticks([0, 1], [comparison.baseline.label, comparison.treatment.label], fontsize=8)
    ax.set(title=f"{comparison.title}\n{measure_label}, per seed", ylabel=measure_label)
    ax.title.set_fontsize(9)
    return [_save(fig, os.path.join(out_dir, f"{comparison.name}_{suffix}.png"))]
