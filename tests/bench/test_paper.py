"""bench/paper/paper.py --quick: the whole experiment driver on 2 seeds and short budgets,
through real tcrl-server processes: every comparison reported with its tests and figures,
every run kept, and a rerun resumes instead of running again."""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DRIVER = os.path.join(HERE, "..", "..", "bench", "paper", "paper.py")
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench", "paper"))
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench"))
import experiment  # noqa: E402


def run_driver(out, *extra):
    cmd = [sys.executable, DRIVER, "--quick", "--out", str(out), "--bin", os.environ["TCRL_BIN_DIR"], *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


def test_quick_mode_reports_every_comparison_and_resumes(tmp_path):
    first = run_driver(tmp_path)
    assert first.returncode == 0, first.stderr
    report = (tmp_path / "paper.md").read_text()
    assert "## Verdicts" in report and "What the paper leaves open" in report
    for c in experiment.COMPARISONS:
        assert f"### {c.title}" in report
    assert report.count("| holds |") + report.count("cannot be told") + report.count("does not hold") >= len(
        experiment.COMPARISONS)
    assert "Wilcoxon p" in report and "rank-biserial" in report
    assert "Holm p" in report and "verdict before the correction" in report

    figures = [line.split("(paper/")[1].rstrip(")") for line in report.splitlines() if line.startswith("![")]
    assert "cartpole_average_case.png" in figures and "pendulum_measures.png" in figures
    for name in figures:
        with open(tmp_path / "paper" / name, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n", name

    run_dir = tmp_path / "paper" / "runs"
    kept = sorted(run_dir.iterdir())
    needed = experiment.specs(experiment.COMPARISONS, [101, 102], experiment.QUICK_BUDGETS, "async")
    assert len(kept) == len(needed)
    record = json.loads(kept[0].read_text())
    assert {"spec", "summary", "episodes"} <= record.keys()
    assert "[" in first.stderr and "kept]" in first.stderr  # the progress line

    assert "## Headline: the TC loss with everything else equal" in report
    headline = report.split("## Headline")[1].split("## Verdicts")[0]
    for name in experiment.HEADLINE:
        title = next(c.title for c in experiment.COMPARISONS if c.name == name)
        assert f"| {title} (" in headline

    # The compact summary rebuilds the same report (tests, Holm, verdicts) with no runs.
    summary = json.loads((tmp_path / "paper_summary.json").read_text())
    assert len(summary["runs"]) == len(needed)
    assert set(summary["comparisons"]) == {c.name for c in experiment.COMPARISONS}
    rebuilt_dir = tmp_path / "rebuilt"
    rebuilt = run_driver(rebuilt_dir, "--from-summary", str(tmp_path / "paper_summary.json"))
    assert rebuilt.returncode == 0, rebuilt.stderr
    rebuilt_report = (rebuilt_dir / "paper.md").read_text()
    assert "Rebuilt by" in rebuilt_report
    assert rebuilt_report.split("## What the paper leaves open")[1] == report.split("## What the paper leaves open")[1]
    assert not (rebuilt_dir / "paper" / "runs").exists() or not list((rebuilt_dir / "paper" / "runs").iterdir())

    # A changed figure changes the recomputed tests: nothing is copied from the summary's verdicts.
    first_test = summary["comparisons"]["cartpole"]["values"]["steps_to_solve"]
    first_test["treatment"] = [v + 1000 for v in first_test["baseline"]]
    (tmp_path / "changed.json").write_text(json.dumps(summary))
    changed = run_driver(tmp_path / "changed", "--from-summary", str(tmp_path / "changed.json"))
    assert changed.returncode == 0, changed.stderr
    assert (tmp_path / "changed" / "paper.md").read_text() != rebuilt_report

    stamps = {p.name: p.stat().st_mtime_ns for p in kept}
    second = run_driver(tmp_path)
    assert second.returncode == 0, second.stderr
    assert {p.name: p.stat().st_mtime_ns for p in run_dir.iterdir()} == stamps  # nothing ran again
    assert "run," not in second.stderr


def test_bad_arguments_are_refused(tmp_path):
    out = run_driver(tmp_path, "--seeds", "7")
    assert out.returncode == 2
    assert "at least 2 seeds" in out.stderr
    for bad in ("a-b", "9-3", "1,,2"):
        out = run_driver(tmp_path, "--seeds", bad)
        assert out.returncode == 2 and "expected numbers and ranges" in out.stderr, bad
    assert not (tmp_path / "paper.md").exists()


def test_a_bad_summary_is_refused(tmp_path):
    (tmp_path / "list.json").write_text("[1, 2]")
    (tmp_path / "old.json").write_text(json.dumps({"format": 0, "comparisons": {}}))
    (tmp_path / "short.json").write_text(json.dumps({"format": 1, "meta": {}, "comparisons": {"cartpole": {}}}))
    full = {c.name: {"seeds": [1, 2], "values": {"eval": {"baseline": [1.0, 2.0], "treatment": [1.0, 2.0]}}}
            for c in experiment.COMPARISONS}
    full["copy30"]["values"]["eval"]["treatment"] = [1.0, "x"]
    (tmp_path / "text.json").write_text(json.dumps({"format": 1, "meta": {}, "comparisons": full}))
    for name, message in (("old.json", "summary format 0"), ("short.json", "no figures for comparison"),
                          ("text.json", "comparison copy30, eval, treatment: expected 2 numbers"),
                          ("list.json", "not a summary"), ("absent.json", "No such file")):
        out = run_driver(tmp_path / "out", "--from-summary", str(tmp_path / name))
        assert out.returncode != 0 and message in out.stderr, (name, out.stderr)
