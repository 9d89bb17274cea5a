"""bench/zone_fmu_runs.py and tcrl-bench-zone-oracle on tiny budgets: the oracle's equations
are the zone FMU's (its next states match the FMU's) and its day beats the map's thermostat;
a small thermostat search beats the plain thermostat on its training days with no parameter
on a bound it could move; the table counts wins and the share of the gap closed."""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DRIVER = os.path.join(HERE, "..", "..", "bench", "zone_fmu_runs.py")
BIN = os.environ.get("TCRL_BIN_DIR", os.path.join(HERE, "..", "..", "build", "bin"))
FMU = os.path.join(BIN, "..", "fmu", "zone_heat_pump.fmu")
MAP = os.path.join(HERE, "..", "..", "envs", "fmu", "zone_heat_pump.toml")


def driver(*args):
    done = subprocess.run([sys.executable, DRIVER, *args, "--bin", BIN, "--fmu", FMU, "--map", MAP],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def plain_day(seed):
    done = subprocess.run([os.path.join(BIN, "tcrl-fmu"), "--fmu", FMU, "--map", MAP, "--baseline", "--seed", str(seed),
                           "--eval-episodes", "1", "--json", "--quiet"], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])["summary"]["eval_returns"][0]


def test_the_oracle_runs_the_fmus_equations_and_beats_the_thermostat():
    done = subprocess.run([os.path.join(BIN, "tcrl-bench-zone-oracle"), "--fmu", FMU, "--map", MAP, "--seed", "1",
                           "--eval-episodes", "1", "--levels", "6", "--choices", "11"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    line = json.loads(done.stdout)
    assert line["model_mismatch"] < 1e-9
    assert line["eval_returns"][0] > plain_day(1) + 0.5  # the plain thermostat pays about 2 EUR a day more
    assert set(line["eval_totals"]) == {"energy", "cost", "discomfort"}


def test_a_small_search_beats_the_plain_thermostat(tmp_path):
    found = json.loads(driver("search", "--seeds", "1", "--eval-days", "2", "--random", "8"))
    assert found["searches"][0]["train_mean_return"] > found["plain_train_mean_return"]
    assert found["parameters_at_a_bound"] == [] or set(found["parameters_at_a_bound"]) <= {"bias", "peak_offset", "setback_end"}
    assert "T_zone" in found["formula"] and found["second_search_gap"] >= 0


def test_the_table_counts_wins_and_the_gap_closed(tmp_path):
    lines = []
    for seed, (plain, tuned, mpc, oracle) in {1: (-6.0, -4.0, -3.5, -3.0), 2: (-5.0, -4.0, -4.2, -3.0)}.items():
        for name, value in (("plain thermostat", plain), ("tuned thermostat", tuned), ("oracle", oracle)):
            lines.append({"seed": seed, "controller": name, "eval_mean_return": value, "eval_totals": {"discomfort": 0.1}})
        lines.append({"seed": seed, "controller": "mpc", "days": 14, "eval_mean_return": mpc, "eval_totals": {"discomfort": 0.0}})
    runs = tmp_path / "runs.jsonl"
    runs.write_text("".join(json.dumps(line) + "\n" for line in lines))
    table = driver("table", str(runs))
    row = next(line for line in table.splitlines() if "mpc, 14 days" in line)
    cells = [cell.strip() for cell in row.split("|")]
    assert cells[5] == "2 of 2" and cells[6] == "1 of 2"
    assert cells[7] == "15 % (-20 .. 50)"  # the median of 50 % and -20 %
