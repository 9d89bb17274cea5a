#!/usr/bin/python3
"""The heat-pump zone FMU (envs/fmu/ZONE.md) as a user brings it: tcrl-fmu with the map as
shipped, against the map's plain thermostat and a thermostat tuned by a search.

    /usr/bin/python3 bench/zone_fmu_runs.py search --seeds 1-3 > zone_thermostat.json
        A random search and then a coordinate search over the thermostat's six parameters
        (occupied set-point, night setback, gain, bias, the setback's end (an optimal start),
        price-peak offset), through tcrl-fmu --baseline on the training seeds' evaluation days; a second,
        independent search says how converged it is, and every parameter's bound is checked.
    /usr/bin/python3 bench/zone_fmu_runs.py runs --seeds 101-110 --days 7,14,28,60 \\
            --thermostat zone_thermostat.json > zone_runs.jsonl
        Per seed: the plain and the tuned thermostat on the evaluation days, then an mpc session
        from nothing (the map and --preset building-15min, nothing else) for each budget of
        days, evaluated greedily on the same days. One JSON line per run.
    /usr/bin/python3 bench/zone_fmu_runs.py oracle --seeds 101-110 >> zone_runs.jsonl
        Per seed, the upper bound on the same days: tcrl-bench-zone-oracle, dynamic programming
        with the plant's exact equations and a perfect forecast.
    /usr/bin/python3 bench/zone_fmu_runs.py table zone_runs.jsonl
        Medians, the spread, how many seeds beat each thermostat, and the share of the gap
        from the tuned thermostat to the oracle each closes (the median of the seeds' shares).

    options: --bin build/bin, --fmu build/fmu/zone_heat_pump.fmu, --map envs/fmu/zone_heat_pump.toml,
             --eval-days 10, --jobs 2; runs: --identify-days D, --no-thermostats
"""
import argparse
import concurrent.futures
import json
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile

from mpc_session_runs import seeds_of

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
STEPS_PER_DAY = 96

# The thermostat's parameters and the ranges searched: wide enough that no optimum sits on a
# bound that could move (the bias's 0 and 1, the offset's 0 and the setback's end at 22:00 or
# 06:00 are the physical ends).
PARAMETERS = {
    "occupied": (19.5, 23.0),   # degC while occupied
    "setback": (12.0, 21.0),    # degC otherwise
    "gain": (0.05, 6.0),        # modulation per kelvin below the set-point
    "bias": (0.0, 1.0),         # modulation at the set-point
    "setback_end": (22.0, 30.0),  # the setback from 22:00 to this hour (30: 06:00 the next day; 22: none)
    "peak_offset": (0.0, 3.0),  # kelvin off the occupied set-point while the price is at its peak
}


def thermostat_formula(p):
    """The map's [incumbent] formula for parameters p (None: the map's own plain thermostat)."""
    # the hour of the night counted on from the evening: 22 to 30
    night_hour = "(hour < 12 ? hour + 24 : hour)"
    setpoint = (f"((occupied > 0.5 || {night_hour} >= {p['setback_end']:.4f}) ? "
                f"(price > 0.4 ? {p['occupied'] - p['peak_offset']:.4f} : {p['occupied']:.4f}) : {p['setback']:.4f})")
    return f"min(1, max(0, {p['bias']:.4f} + {p['gain']:.4f}*({setpoint} - T_zone)))"


def map_with(base_map, formula, directory):
    """The map's text with its incumbent replaced, written where its weather file is found."""
    with open(base_map) as f:
        text = f.read()
    text = re.sub(r'(\[incumbent\]\s*\ncontinuous = \[ )"[^"]*"', lambda m: m.group(1) + '"' + formula + '"', text)
    text = text.replace('file = "zone_weather.csv"',
                        'file = "' + os.path.join(os.path.dirname(os.path.abspath(base_map)), "zone_weather.csv") + '"')
    fd, path = tempfile.mkstemp(suffix=".toml", dir=directory)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    return path


def last_summary(out):
    return json.loads(out.strip().splitlines()[-1])["summary"]


def baseline_days(args, map_path, seed):
    done = subprocess.run([os.path.join(args.bin, "tcrl-fmu"), "--fmu", args.fmu, "--map", map_path, "--baseline",
                           "--seed", str(seed), "--eval-episodes", str(args.eval_days), "--json", "--quiet"],
                          capture_output=True, text=True, check=True)
    return last_summary(done.stdout)


def thermostat_score(args, p, seeds, directory):
    path = map_with(args.map, thermostat_formula(p), directory)
    try:
        return statistics.mean(baseline_days(args, path, s)["eval_mean_return"] for s in seeds)
    finally:
        os.remove(path)


def one_search(args, seeds, rng, directory, log):
    def clipped(p):
        return {k: min(max(v, PARAMETERS[k][0]), PARAMETERS[k][1]) for k, v in p.items()}

    best, best_score, evaluations = None, float("-inf"), 0
    for _ in range(args.random):
        p = {k: rng.uniform(*r) for k, r in PARAMETERS.items()}
        score = thermostat_score(args, p, seeds, directory)
        evaluations += 1
        if score > best_score:
            best, best_score = p, score
    # coordinate search: each parameter a step either way, the step halved when none helps
    step = {k: (r[1] - r[0]) / 8 for k, r in PARAMETERS.items()}
    while max(step[k] / (PARAMETERS[k][1] - PARAMETERS[k][0]) for k in step) > 1 / 256:
        improved = False
        for k in PARAMETERS:
            for sign in (1, -1):
                p = clipped({**best, k: best[k] + sign * step[k]})
                if p == best:
                    continue
                score = thermostat_score(args, p, seeds, directory)
                evaluations += 1
                if score > best_score + 1e-9:
                    best, best_score, improved = p, score, True
                    break
        if not improved:
            step = {k: v / 2 for k, v in step.items()}
        print(f"  {best_score:.4f} {json.dumps({k: round(v, 3) for k, v in best.items()})}", file=log, flush=True)
    return best, best_score, evaluations


def search(args):
    seeds = seeds_of(args.seeds)
    with tempfile.TemporaryDirectory() as directory:
        plain = statistics.mean(baseline_days(args, args.map, s)["eval_mean_return"] for s in seeds)
        results = []
        for which in range(2):
            print(f"search {which + 1} of 2", file=sys.stderr)
            best, score, evaluations = one_search(args, seeds, random.Random(1000 + which), directory, sys.stderr)
            results.append({"parameters": best, "train_mean_return": score, "evaluations": evaluations})
    best = max(results, key=lambda r: r["train_mean_return"])
    at_bound = [k for k, v in best["parameters"].items()
                if min(abs(v - PARAMETERS[k][0]), abs(v - PARAMETERS[k][1])) < 1e-6]
    print(json.dumps({"seeds": seeds, "eval_days": args.eval_days, "plain_train_mean_return": plain,
                      "searches": results, "best": best["parameters"], "formula": thermostat_formula(best["parameters"]),
                      "parameters_at_a_bound": at_bound,
                      "second_search_gap": abs(results[0]["train_mean_return"] - results[1]["train_mean_return"])},
                     indent=1))


def start_server(args, state_dir):
    server = subprocess.Popen([os.path.join(args.bin, "tcrl-server"), "--endpoint", "tcp://127.0.0.1:*", "--state-dir",
                               state_dir, "--log-level", "warn"], stdout=subprocess.PIPE, text=True)
    return server, server.stdout.readline().strip().rsplit(" ", 1)[-1]


def runs(args):
    with open(args.thermostat) as f:
        tuned = json.load(f)["formula"]
    seeds, budgets = seeds_of(args.seeds), [int(d) for d in args.days.split(",")]
    with tempfile.TemporaryDirectory() as directory:
        tuned_map = map_with(args.map, tuned, directory)
        server, endpoint = start_server(args, os.path.join(directory, "state"))

        def one(job):
            seed, days = job
            if days == 0:
                plain, rule = baseline_days(args, args.map, seed), baseline_days(args, tuned_map, seed)
                return [{"seed": seed, "controller": name, "eval_mean_return": s["eval_mean_return"],
                         "eval_returns": s["eval_returns"], "eval_totals": s["eval_totals"]}
                        for name, s in (("plain thermostat", plain), ("tuned thermostat", rule))]
            identify = ["--identify", str(args.identify_days * STEPS_PER_DAY)] if args.identify_days else []
            done = subprocess.run([os.path.join(args.bin, "tcrl-fmu"), "--endpoint", endpoint, "--fmu", args.fmu,
                                   "--map", args.map, "--algo", "mpc", "--preset", "building-15min", "--steps",
                                   str(days * STEPS_PER_DAY), "--seed", str(seed), "--eval-episodes",
                                   str(args.eval_days), "--json", "--quiet", *identify],
                                  capture_output=True, text=True, check=True)
            lines = [json.loads(line) for line in done.stdout.strip().splitlines()]
            s = lines[-1]["summary"]
            train = [line for line in lines if "summary" not in line]
            days_of = f"{args.identify_days} day{'s' if args.identify_days != 1 else ''}"
            name = "mpc" + (f", {days_of} of identification by the map's incumbent" if args.identify_days else "")
            return [{"seed": seed, "controller": name, "days": days, "eval_mean_return": s["eval_mean_return"],
                     "eval_returns": s["eval_returns"], "eval_totals": s["eval_totals"],
                     "train_mean_return": statistics.mean(line["return"] for line in train),
                     "first_week_mean_return": statistics.mean(line["return"] for line in train[:7]),
                     "first_week_discomfort": statistics.mean(line["totals"]["discomfort"] for line in train[:7]),
                     "first_week_worst_discomfort": max(line["totals"]["discomfort"] for line in train[:7])}]

        try:
            jobs = [(seed, days) for seed in seeds for days in ([] if args.no_thermostats else [0]) + budgets]
            with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
                for lines in pool.map(one, jobs):
                    for line in lines:
                        print(json.dumps(line), flush=True)
        finally:
            server.send_signal(signal.SIGTERM)
            server.wait(timeout=60)


def oracle(args):
    def one(seed):
        done = subprocess.run([os.path.join(args.bin, "tcrl-bench-zone-oracle"), "--fmu", args.fmu, "--map", args.map,
                               "--seed", str(seed), "--eval-episodes", str(args.eval_days)],
                              capture_output=True, text=True, check=True)
        return done.stdout.strip()

    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for line in pool.map(one, seeds_of(args.seeds)):
            print(line, flush=True)


def table(args):
    lines = [json.loads(line) for path in args.files for line in open(path) if line.strip()]
    by = {}
    for line in lines:
        key = line["controller"] + (f", {line['days']} days" if "days" in line else "")
        by.setdefault(key, {})[line["seed"]] = line
    plain, tuned, bound = by["plain thermostat"], by["tuned thermostat"], by.get("oracle", {})

    def gap_closed(rows):
        shares = [(rows[s]["eval_mean_return"] - tuned[s]["eval_mean_return"]) /
                  (bound[s]["eval_mean_return"] - tuned[s]["eval_mean_return"]) for s in rows if s in bound and s in tuned]
        return f"{100 * statistics.median(shares):.0f} % ({100 * min(shares):.0f} .. {100 * max(shares):.0f})" if shares else "-"

    print("| controller | mean EUR/day (median of seeds) | range over seeds | discomfort K.h/day (median) | "
          "beats plain | beats tuned | tuned-to-oracle gap closed (median, range) |")
    print("|---|---|---|---|---|---|---|")
    def order(key):  # the thermostats, the sessions by budget, the oracle
        budget = by[key][next(iter(by[key]))].get("days", 0)
        return (key == "oracle", "days" in key, "identification" in key, budget, key)

    for key in sorted(by, key=order):
        rows = by[key]
        returns = [rows[s]["eval_mean_return"] for s in sorted(rows)]
        discomfort = [rows[s]["eval_totals"]["discomfort"] for s in sorted(rows)]
        beats = lambda ref: sum(rows[s]["eval_mean_return"] > ref[s]["eval_mean_return"] for s in rows if s in ref)
        print(f"| {key} | {statistics.median(returns):.3f} | {min(returns):.3f} .. {max(returns):.3f} | "
              f"{statistics.median(discomfort):.3f} | {beats(plain)} of {len(rows)} | {beats(tuned)} of {len(rows)} | "
              f"{gap_closed(rows)} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=["search", "runs", "oracle", "table"])
    parser.add_argument("files", nargs="*", help="table: the runs' JSON lines")
    parser.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    parser.add_argument("--fmu", default=os.path.join(ROOT, "build", "fmu", "zone_heat_pump.fmu"))
    parser.add_argument("--map", default=os.path.join(ROOT, "envs", "fmu", "zone_heat_pump.toml"))
    parser.add_argument("--seeds", default="1-3")
    parser.add_argument("--days", default="14")
    parser.add_argument("--eval-days", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--random", type=int, default=300, help="search: random draws before the coordinate search")
    parser.add_argument("--thermostat", help="runs: the search's JSON (its formula is the tuned thermostat)")
    parser.add_argument("--identify-days", type=int, default=0,
                        help="runs: the map's thermostat, perturbed, drives the first days (tcrl-fmu --identify)")
    parser.add_argument("--no-thermostats", action="store_true", help="runs: the mpc sessions only")
    args = parser.parse_args()
    {"search": search, "runs": runs, "oracle": oracle, "table": table}[args.mode](args)


if __name__ == "__main__":
    main()
