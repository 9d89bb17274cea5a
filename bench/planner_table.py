"""Rows of bench/RESULTS.md's model-based tables for a bundled building plant: each run given
(one JSON line per seed, from tcrl-bench-plant-planner or tcrl-bench-plant-reference) beside
the tuned rule, the oracle and the forecast MPC of the same held-out seeds and days
(bench/results/cooling_residual_0.12.json; with --plant heating first,
bench/results/heating_residual_0.12.json, returns in cents). Per run: the median return per day, the comfort
violation (median and worst seed), the share of the rule-to-oracle gap closed (median and
range over seeds), on how many seeds it beats the rule, the planning time per decision, and
for an mpc session the model's open-loop error over its horizon at the end of training
(model_horizon_error, median over seeds: the zones' larger one in K, and the learned
reward's sum).

    /usr/bin/python3 bench/planner_table.py [--plant heating] NAME RUN.jsonl [NAME RUN.jsonl ...]
    /usr/bin/python3 bench/planner_table.py --references RULE.jsonl ORACLE.jsonl NAME RUN.jsonl ...
        (other seeds' rule and oracle, from tcrl-bench-plant-reference: training seeds' tables)
"""
import json
import os
import statistics as st
import sys

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def by_seed(rows):
    return {int(k): v for k, v in rows.items()}


def row(name, runs, rule, oracle):
    seeds = sorted(runs)
    missing = [s for s in seeds if s not in rule or s not in oracle]
    if missing:
        sys.exit(f"planner_table: seeds {missing} have no reference runs")
    gaps = [(runs[s]["return"] - rule[s]["return"]) / (oracle[s]["return"] - rule[s]["return"]) for s in seeds]
    beats = sum(runs[s]["return"] > rule[s]["return"] for s in seeds)
    violation = [runs[s]["violation_kh"] for s in seeds]
    timing = ""
    if all("plan_ms_median" in runs[s] for s in seeds):
        timing = f" {st.median(runs[s]['plan_ms_median'] for s in seeds):.1f} / {max(runs[s]['plan_ms_p99'] for s in seeds):.1f} |"
    model = ""
    if all(runs[s].get("model_horizon_error") for s in seeds):
        errors = [runs[s]["model_horizon_error"]["rmse"] for s in seeds]
        model = f" {st.median(max(e[0], e[1]) for e in errors):.3f} K / {st.median(e[-1] for e in errors):.3f} |"
    return (f"| {name} | {st.median(runs[s]['return'] for s in seeds):.2f} | {st.median(violation):.3f} ({max(violation):.3f}) "
            f"| {100 * st.median(gaps):.0f} % ({100 * min(gaps):.0f} to {100 * max(gaps):.0f} %) | {beats} of {len(seeds)} |"
            + (timing or " |") + (model or " |"))


def lines_by_seed(path):
    try:
        return {line["seed"]: line for line in map(json.loads, open(path))}
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"planner_table: {path}: {e}")


def main(argv):
    plant = "cooling"
    if argv[:1] == ["--plant"]:
        if len(argv) < 2 or argv[1] not in ("cooling", "heating"):
            sys.exit(__doc__)
        plant, argv = argv[1], argv[2:]
    unit = "€/day" if plant == "cooling" else "c/day"
    if argv[:1] == ["--references"]:
        if len(argv) < 3:
            sys.exit(__doc__)
        rule, oracle = lines_by_seed(argv[1]), lines_by_seed(argv[2])
        references = [("tuned rule", rule), ("oracle", oracle)]
        argv = argv[3:]
    else:
        reference = json.load(open(os.path.join(RESULTS, f"{plant}_residual_0.12.json")))
        rule, oracle = by_seed(reference["tuned rule"]), by_seed(reference["oracle"])
        references = [("tuned rule", rule), ("oracle", oracle),
                      ("forecast MPC (exact equations)", by_seed(reference["forecast MPC"]))]
    if len(argv) % 2 != 0 or not argv:
        sys.exit(__doc__)
    print(f"| controller | {unit} | discomfort K·h/day (worst seed) | gap closed (range) | beats the rule | plan ms median / p99 "
          "| model error over the horizon: zones / reward |")
    print("|---|---|---|---|---|---|---|")
    for name, rows in references:
        print(row(name, rows, rule, oracle))
    for name, path in zip(argv[0::2], argv[1::2]):
        print(row(name, lines_by_seed(path), rule, oracle))


if __name__ == "__main__":
    main(sys.argv[1:])
