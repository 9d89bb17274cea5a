"""bench/plant_controllers.py end to end on tiny budgets: the rule search writes rules that
beat the simple baseline on their training days, and the report puts every controller in
one table with wins and the share of the gap closed."""
import json
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
DRIVER = os.path.join(HERE, "..", "..", "bench", "plant_controllers.py")
BIN = os.environ.get("TCRL_BIN_DIR", os.path.join(HERE, "..", "..", "build", "bin"))


def driver(*args):
    done = subprocess.run([sys.executable, DRIVER, *args, "--bin", BIN], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def baseline_return(plant, seeds):
    out = subprocess.run([os.path.join(BIN, "tcrl-bench-plant-reference"), "--plant", plant, "--seeds", seeds],
                         capture_output=True, text=True, check=True).stdout
    returns = [json.loads(line)["return"] for line in out.splitlines()]
    return sum(returns) / len(returns)


@pytest.mark.parametrize("plant", ["cooling", "heating"])
def test_a_tiny_search_and_report(tmp_path, plant):
    rules = tmp_path / "rules.json"
    driver("--plant", plant, "tune", "--train-seeds", "1-2", "--popsize", "4", "--maxiter", "4", "--rules", str(rules))
    tuned = json.loads(rules.read_text())
    assert tuned["plant"] == plant and tuned["train_seeds"] == "1-2"
    whole = tuned["rules"][plant]
    assert len(whole["parameters"]) == 9
    # Even a tiny search beats the strawman on the days it searched.
    assert whole["training_return"] > baseline_return(plant, "1-2")
    # No parameter sits on a bound the search could have moved, and a second search checked it.
    sys.path.insert(0, os.path.dirname(DRIVER))
    from plant_controllers import PLANTS, on_soft_bounds
    parameters = PLANTS[plant]["parameters"]
    box = [tuple(whole["box"][name]) for name, *_ in parameters]
    assert not on_soft_bounds(parameters, box, [whole["parameters"][name] for name, *_ in parameters])
    convergence = whole["convergence"]
    assert whole["training_return"] == max(convergence["first_search"], convergence["second_search"])
    assert convergence["gap"] == pytest.approx(abs(convergence["first_search"] - convergence["second_search"]))

    report = driver("--plant", plant, "report", "--seeds", "101", "--budgets", "300", "--grid-step", "0.5",
                    "--rules", str(rules), "--json", str(tmp_path / "runs.json"))
    rows = {line.split("|")[1].strip(): line for line in report.splitlines() if line.startswith("| ")}
    for name in ("simple baseline", "tuned rule", "oracle", "forecast MPC", "tc-hybrid, 300 steps", "hybrid, 300 steps"):
        assert name in rows, report
    assert rows["tuned rule"].split("|")[6].strip() == "-"  # it is the bar, not a contender
    assert rows["oracle"].rstrip(" |").endswith("100 %")  # the oracle closes its own gap
    runs = json.loads((tmp_path / "runs.json").read_text())
    assert runs["oracle"]["101"]["return"] >= runs["tuned rule"]["101"]["return"]
    assert runs["forecast MPC"]["101"]["return"] >= runs["tuned rule"]["101"]["return"]


def test_only_soft_bounds_count_as_an_optimum_on_the_edge():
    sys.path.insert(0, os.path.dirname(DRIVER))
    from plant_controllers import on_soft_bounds
    parameters = [("free", 0.0, 10.0, ""), ("floored", 0.0, 10.0, "lo"), ("fixed", -1.0, 1.0, "lohi")]
    box = [(0.0, 10.0), (0.0, 10.0), (-1.0, 1.0)]
    assert on_soft_bounds(parameters, box, [5.0, 0.0, 1.0]) == []  # the hard ones are the parameter's own
    assert on_soft_bounds(parameters, box, [9.95, 10.0, 0.0]) == [(0, "hi"), (1, "hi")]
    assert on_soft_bounds(parameters, box, [0.05, 5.0, -1.0]) == [(0, "lo")]
    assert on_soft_bounds(parameters, box, [0.2, 5.0, 0.0]) == []  # 2 % of the range in: not on it


def test_residual_runs_learn_on_the_tuned_rule_of_their_variant():
    rules = os.path.join(HERE, "..", "..", "bench", "results", "cooling_rules.json")
    out = driver("ablate", "--residual", "--variant", "tc-ddpg, set-point fixed", "--seeds", "1", "--steps", "300",
                 "--try", "", "--try=--keep-best 1 --validation-episodes 1 noise_sigma=0.2", "--rules", rules)
    assert out.startswith("tc-ddpg, set-point fixed, --residual on the tuned rule, seeds 1, 300 steps"), out
    for label in ("(preset only)", "--keep-best 1 --validation-episodes 1 noise_sigma=0.2"):
        row = [line for line in out.splitlines() if line.startswith(f"| {label} |")]
        assert len(row) == 1 and row[0].rstrip(" |").endswith("/1"), out


def test_a_try_splits_into_settings_and_tcrl_train_flags():
    sys.path.insert(0, os.path.dirname(DRIVER))
    from plant_controllers import split_try
    assert split_try(["dqn_gamma=0.9", "--keep-best", "20", "twin_critic=true", "--quiet"], ("--residual",)) == \
        (["dqn_gamma=0.9", "twin_critic=true"], ("--residual", "--keep-best", "20", "--quiet"))
    assert split_try([], ()) == ([], ())


@pytest.mark.parametrize("args, said", [
    (["--seeds", "x"], "expected seeds and ranges"),
    (["--seeds", "9-3"], "runs backwards"),
    (["--controller", "rule", "--rule", "1,2"], "has 9 parameters"),
    (["--controller", "rule", "--rule", "1,2,x,4,5,6,7,8,9"], "is not a number"),
    (["--plant", "heating", "--variant", "cooling"], "is not a heating env"),
    (["--controller", "oracle", "--variant", "cooling-valves"], "the oracle runs the whole plant"),
    (["--controller", "forecast-mpc", "--variant", "heating-stage", "--plant", "heating"],
     "the forecast-mpc runs the whole plant"),
])
def test_the_reference_tool_refuses_bad_arguments_with_the_reason(args, said):
    done = subprocess.run([os.path.join(BIN, "tcrl-bench-plant-reference"), *args], capture_output=True, text=True)
    assert done.returncode == 2 and said in done.stderr, done.stderr
    assert done.stdout == ""


@pytest.mark.parametrize("args, said", [
    (["tune", "--max-widenings", "-1"], "-1 is less than 0"),
    (["tune", "--refine-evaluations", "0"], "0 is less than 1"),
    (["report", "--seeds", "101", "--forecast-mpc-from", "/nonexistent/runs.json"], "not a file of forecast MPC runs"),
])
def test_the_driver_refuses_bad_arguments_with_the_reason(args, said):
    done = subprocess.run([sys.executable, DRIVER, *args, "--bin", BIN], capture_output=True, text=True, timeout=120)
    assert done.returncode != 0 and said in done.stderr, done.stderr
