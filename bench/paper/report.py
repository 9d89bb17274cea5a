"""Writes the experiment's Markdown report from the analysed comparisons."""
import stats

OPEN_QUESTIONS = """\
## What the paper leaves open, and how we chose

- **Number of runs.** The paper never states how many runs it compared. Its cart-pole
  p-value, 0.001953, is exactly 2/2^10, the smallest two-sided p the exact Wilcoxon
  signed-rank test can give for 10 pairs: all 10 pairs favoured TC-DQN. We run {n} paired
  seeds ({seeds}), chosen from seeds nobody tuned on (tcrl's defaults were chosen on seeds
  1-30); at 10 pairs a single pair against the rest already moves p to 0.0039, so 10 pairs
  can only confirm a very consistent effect.
- **Pairing.** The two arms of a pair share the seed, and with it the initial weights, the
  environment's starts and the replay draws (every use of randomness has its own stream),
  so they differ only in what is compared until their policies diverge.
- **Stop rule and budgets.** Cart-pole runs a fixed budget of {cartpole_budget} env steps;
  "steps to the stop rule" is the end of the first episode at which the last 10 training
  returns averaged above 490 (tcrl's rule; the paper preset uses "490 or more"), and a run
  that never met it counts as the whole budget. The learning curves go on after the rule
  is met, so they also show whether a solved agent stays solved. Pendulum runs
  {pendulum_budget} env steps ({pendulum_episodes} episodes of 200 steps).
- **"Above-average rewards in a 200-step period".** Counted per episode (one episode is
  200 steps) against one average: the mean step reward over every step of both arms'
  runs of the comparison, so both arms are counted against the same bar.
- **Standard deviation.** Cart-pole: the standard deviation of the episode return across
  seeds at each env step, averaged over the run (the paper's single figures, 170 and 166,
  read as such an average). Pendulum: both the standard deviation of the step rewards
  within each episode (the figure) and of the return across seeds (the table).
- **p-values** are two-sided, from scipy's exact null distribution when there are at most
  50 pairs and none of them equal, else from the normal approximation. Tied differences
  do not switch the exact method off: with ties it still uses the untied distribution, so
  its p is then close to exact, not exact. A pair with equal values (two unsolved
  cart-pole runs, both at the budget) is dropped, as Wilcoxon's method does, and switches
  scipy to the normal approximation.
- **Effect size.** The matched-pairs rank-biserial correlation r: the share of the rank
  sum of pairs in which the treatment is higher minus the share in which it is lower
  (+1: every pair higher, -1: every pair lower, 0: balanced). The verdict reads the sign
  of r together with p < 0.05; "cannot be told" means no significant difference at this
  number of pairs, not that the two are equal.
- **Many tests at once.** The report runs one test per measure per comparison, dozens in
  all, so some would pass p < 0.05 by chance alone. Every table shows the test's own p and
  its Holm-adjusted p over the report's whole family of tests; verdicts read the adjusted
  one, and the verdicts table also shows what the unadjusted p would have said.
"""


def _num(x, digits=1):
    if x is None:
        return "-"
    if abs(x) >= 1000:
        return f"{x:,.0f}".replace(",", " ")
    return f"{x:.{digits}f}"


def _p(p):
    return "-" if p is None else (f"{p:.2g}" if p < 0.001 else f"{p:.4f}")


def _summary(values):
    lo, mid, hi = stats.quartiles(values)
    return f"{_num(mid)} [{_num(lo)}, {_num(hi)}]"


def _tests_table(result):
    c = result["comparison"]
    lines = [f"| measure | better | {c.baseline.label}: median [IQR] | {c.treatment.label}: median [IQR] | "
             "median paired difference | Wilcoxon p | Holm p | r | verdict (Holm) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for t in result["tests"].values():
        test = t["test"]
        lines.append(f"| {t['label']} | {t['better'] or '-'} | {_summary(t['baseline'])} | {_summary(t['treatment'])} | "
                     f"{_num(test['median_diff'])} | {_p(test['p'])} | {_p(test.get('holm_p'))} | {test['r']:+.2f} | "
                     f"{t['verdict']} |")
    return "\n".join(lines)


def _arms_table(result):
    c = result["comparison"]
    lines = ["| arm | algo | settings | solved | sd across seeds (mean over the run) |", "|---|---|---|---|---|"]
    for key, arm in (("baseline", c.baseline), ("treatment", c.treatment)):
        a = result["arms"][key]
        settings = ", ".join(arm.settings) or "defaults"
        if arm.preset != "tcrl":
            settings = f"preset {arm.preset}" + (f", {settings}" if arm.settings else "")
        solved = f"{a['solved']}/{a['n']}" if c.env == "cartpole" else f"{a['solved']}/{a['n']} (last-10 ≥ -200)"
        lines.append(f"| {arm.label} | {arm.algo} | {settings} | {solved} | {_num(a['mean_sd_across_seeds'])} |")
    return "\n".join(lines)


def comparison_section(result, figures, level="##"):
    c = result["comparison"]
    parts = [f"{level} {c.title}", "", f"Claim: {c.claim}.", "", _arms_table(result), "", _tests_table(result), ""]
    if "threshold" in result:
        parts += [f"The average step reward both arms are counted against: {result['threshold']:.3f}.", ""]
    parts += [f"![{name}](paper/{name})" for name in figures]
    return "\n".join(parts) + "\n"


def headline(results):
    """The paper's claims where only the TC loss differs between the arms."""
    lines = ["## Headline: the TC loss with everything else equal", "",
             "tcrl's defaults differ between the arms in more than the TC loss: DQN copies its target every "
             "100 gradient steps and TC-DQN every 30, and TC-DDPG also copies its critic hard and adds noise to "
             "the target action. So the paper's claims are judged here on the comparisons that hold everything "
             "but the loss equal; the defaults comparisons follow in the verdicts table and their sections.", "",
             "| comparison | measure | better | baseline: median | treatment: median | Holm p | r | verdict (Holm) |",
             "|---|---|---|---|---|---|---|---|"]
    for result in results:
        c = result["comparison"]
        for t in (t for t in result["tests"].values() if t["primary"]):
            lines.append(f"| {c.title} ({c.baseline.label} against {c.treatment.label}) | {t['label']} | "
                         f"{t['better']} | {_num(stats.quartiles(t['baseline'])[1])} | "
                         f"{_num(stats.quartiles(t['treatment'])[1])} | {_p(t['test'].get('holm_p'))} | "
                         f"{t['test']['r']:+.2f} | {t['verdict']} |")
    return "\n".join(lines) + "\n"


def verdict_table(results):
    lines = ["| comparison | measure | p | Holm p | r | verdict (Holm) | verdict before the correction |",
             "|---|---|---|---|---|---|---|"]
    for result in results:
        for t in result["tests"].values():
            if not t["primary"]:
                continue
            lines.append(f"| {result['comparison'].title} | {t['label']} | {_p(t['test']['p'])} | "
                         f"{_p(t['test'].get('holm_p'))} | {t['test']['r']:+.2f} | {t['verdict']} | "
                         f"{t.get('verdict_unadjusted', t['verdict'])} |")
    return "\n".join(lines)


def write(path, header, sections):
    with open(path, "w") as f:
        f.write(header)
        for section in sections:
            f.write("\n" + section)
