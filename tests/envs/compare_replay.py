#!/usr/bin/python3
"""Runs tcrl-env-replay on a golden file's inputs and compares its output to 1e-9.

Usage: compare_replay.py TCRL_ENV_REPLAY ENV GOLDEN.jsonl
"""
import json
import subprocess
import sys


def close(a, b, tol=1e-9):
    if isinstance(a, list):
        return len(a) == len(b) and all(close(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    return abs(a - b) <= tol


def main():
    binary, env, golden_path = sys.argv[1:4]
    cases = [json.loads(line) for line in open(golden_path)]
    stdin = "".join(json.dumps({"initial_state": c["initial_state"], "actions": c["actions"]}) + "\n"
                    for c in cases)
    stdin += '{"initial_state": [1, 2], "actions": "oops"}\n'  # one bad line in the middle
    stdin += stdin.splitlines()[0] + "\n"
    run = subprocess.run([binary, "--env", env], input=stdin, capture_output=True, text=True)
    lines = [json.loads(line) for line in run.stdout.splitlines()]
    assert run.returncode == 1, f"expected exit 1 for the bad line, got {run.returncode}"
    assert len(lines) == len(cases) + 2, f"expected {len(cases) + 2} lines, got {len(lines)}"
    assert "error" in lines[len(cases)] and "line" in lines[len(cases)]["error"], lines[len(cases)]
    for i, (got, want) in enumerate(zip(lines[:len(cases)] + [lines[-1]], cases + [cases[0]])):
        for key in ("states", "observations", "rewards", "terminated", "truncated"):
            assert close(got[key], want[key]), f"case {i}: {key} differs"
    print(f"{len(cases) + 1} trajectories match, bad line reported: {len(cases) + 1} passed, 0 failed")


if __name__ == "__main__":
    main()
