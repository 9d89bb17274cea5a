"""The experiment's compact summary, bench/results/paper_summary.json: per comparison the
per-seed figures every test reads (analysis.measure), and per run its summary line, so
the report's tests, Holm adjustment and verdicts can be rechecked from a file of a few
hundred kilobytes (paper.py --from-summary) instead of the runs' 40-minute rerun."""
import json

FORMAT = 1
RUN_FIELDS = ("seed", "steps", "solved", "solved_at_step", "eval_mean_return", "final_mean_return")


def run_line(record):
    """One run's spec and the figures of its summary line (no episodes)."""
    s = record["summary"]
    spec = record["spec"]
    return {"env": spec["env"], "algo": spec["algo"], "preset": spec["preset"], "settings": list(spec["settings"]),
            "learner": spec["learner"], "episodes": len(record["episodes"]), "wall_s": round(record["wall_s"], 2),
            **{k: s.get(k) for k in RUN_FIELDS}}


def write(path, meta, measured, sync_measured, records):
    """meta: how the experiment ran (command, date, machine, seeds, budgets, learner, runs,
    run time); measured and sync_measured: {comparison name: analysis.measure(...)};
    records: every run record the comparisons read."""
    doc = {"format": FORMAT, "meta": meta, "comparisons": measured, "sync_comparisons": sync_measured,
           "runs": sorted((run_line(r) for r in records), key=lambda r: (r["learner"], r["env"], r["algo"],
                                                                          r["preset"], r["settings"], r["seed"]))}
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def load(path, comparisons):
    """(meta, measured, sync_measured) from a summary; refuses one of another format or one
    that lacks a comparison the experiment has."""
    with open(path) as f:
        doc = json.load(f)
    if not isinstance(doc, dict) or not isinstance(doc.get("comparisons"), dict):
        raise ValueError(f"{path}: not a summary (a JSON object with format, meta and comparisons)")
    if doc.get("format") != FORMAT:
        raise ValueError(f"{path}: summary format {doc.get('format')!r}, this driver reads {FORMAT}")
    missing = [c.name for c in comparisons if c.name not in doc["comparisons"]]
    if missing:
        raise ValueError(f"{path}: no figures for comparison(s) {', '.join(missing)}")
    sync = doc.get("sync_comparisons", {})
    for name, measured in list(doc["comparisons"].items()) + [(n + " (sync)", m) for n, m in sync.items()]:
        _check_measured(path, name, measured)
    return doc["meta"], doc["comparisons"], sync


def _check_measured(path, name, measured):
    """Every test's figures: two lists of numbers, one per seed."""
    n = len(measured.get("seeds", []))
    for key, arms in measured.get("values", {}).items():
        for arm in ("baseline", "treatment"):
            values = arms.get(arm) if isinstance(arms, dict) else None
            if not isinstance(values, list) or len(values) != n or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                raise ValueError(f"{path}: comparison {name}, {key}, {arm}: expected {n} numbers, one per seed")
