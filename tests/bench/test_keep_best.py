"""bench/keep_best.py end to end on one seed: each seed runs with and without --keep-best
(kept apart by their run keys), and the table has both policies of every env."""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DRIVER = os.path.join(HERE, "..", "..", "bench", "keep_best.py")
BIN = os.environ.get("TCRL_BIN_DIR", os.path.join(HERE, "..", "..", "build", "bin"))


def test_one_seed_runs_both_ways_and_a_rerun_reuses_the_kept_runs(tmp_path):
    args = [sys.executable, DRIVER, "--seeds", "1", "--every", "10", "--runs", str(tmp_path), "--bin", BIN]
    done = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    for env in ("cartpole", "pendulum"):
        for policy in ("final", "kept best"):
            assert f"| {env} | {policy} |" in done.stdout, done.stdout
    records = {name: json.loads((tmp_path / name).read_text()) for name in os.listdir(tmp_path)}
    assert len(records) == 4
    with_flag = [r for name, r in records.items() if "keep-best_10" in name]
    assert len(with_flag) == 2 and all(r["summary"]["kept_best"]["validations"] > 1 for r in with_flag)
    assert all(r["summary"]["kept_best"] is None for name, r in records.items() if "keep-best" not in name)

    again = subprocess.run(args, capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and again.stdout == done.stdout, again.stderr
    assert "run," not in again.stderr  # nothing was run again
