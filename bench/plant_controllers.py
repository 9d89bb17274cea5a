#!/usr/bin/python3
"""A building plant judged the way a control engineer judges a controller (envs/COOLING.md,
envs/HEATING.md): every learned variant against a rule tuned by a search on training
seeds and against an oracle that knows each day in advance, on held-out seeds.
--plant cooling (default) or heating.

  tune     searches the rule's nine parameters on the training seeds' evaluation days, for
           the whole plant and for each single-head variant (scipy's differential
           evolution, then a Nelder-Mead refinement; a soft bound an optimum sits on is
           moved out and the search run again; a second search from another seed checks
           the first), and writes them, their final box and both searches' results to
           --rules (bench/results/PLANT_rules.json)
  ablate   one learned variant with each of several settings (--try) on training seeds,
           against the tuned rule: the levers and what they did
  report   on the held-out seeds: the simple baseline, the tuned rules, the oracle, the
           forecast MPC (the exact model and a forecast instead of the day), and each
           learned variant trained with --preset (default building-15min, nothing else
           set) for each budget of --budgets; prints per controller the median cost,
           energy and comfort violation per day, how many seeds beat the tuned rule, and the
           median share of the gap between the tuned rule and the oracle it closes;
           with --residual, each learned variant learns a correction to the tuned rule of
           its variant (tcrl-train --residual --rule) instead of acting alone; with
           --train-flags, every learned run gets those tcrl-train flags too. The
           building-15min preset keeps the best policy (--keep-best 20), so its runs
           simulate a quarter more days than their budget: 84 096 steps and their
           validations are 3 years and a day; --train-flags="--keep-best 0" turns it off

    bench/plant_controllers.py [--plant heating] tune [--train-seeds 1-20]
    bench/plant_controllers.py [--plant heating] ablate [--seeds 1-5] --try "" --try "dqn_gamma=0.97 ddpg_gamma=0.97"
    bench/plant_controllers.py [--plant heating] report [--seeds 101-110] [--budgets 16000,40000,84096] [--jobs 2] [--residual]
        [--forecast-mpc-from bench/results/cooling_forecast_mpc.json]
        [--train-flags="--keep-best 0"]
"""
import argparse
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys
import time

from scipy.optimize import differential_evolution, minimize

HERE = os.path.dirname(os.path.abspath(__file__))
DAYS = 5  # evaluation days per seed (tcrl-train --eval-episodes 5)

# Per plant: the rule's parameters (envs/*_rule.h) as (name, low, high, hard), where low and
# high are where the search starts and hard says which of them are the parameter's own
# limits ("lo", "hi", both or none: a supply temperature past the plant's set-points, a
# valve split past fully one way, a negative duration mean nothing); a soft bound is moved
# out whenever an optimum lands on it. Then the env variants (the whole plant first) and
# the learned variants as (label, env, algo).
PLANTS = {
    "cooling": {
        "parameters": [("valve_closed", 19.5, 23.5, ""), ("valve_band", 0.05, 4.0, "lo"), ("supply", 6.0, 14.0, "lohi"),
                       ("supply_hot", 6.0, 14.0, "lohi"), ("precool_hours", 0.0, 9.0, "lo"),
                       ("precool_shift", 0.0, 3.0, ""), ("precool_supply", 6.0, 14.0, "lohi"),
                       ("peak_shift", 0.0, 3.0, ""), ("peak_supply", 6.0, 14.0, "lohi")],
        "variants": ["cooling", "cooling-setpoint", "cooling-valves"],
        "learned": [("tc-hybrid", "cooling", "tc-hybrid"), ("hybrid", "cooling", "hybrid"),
                    ("tc-dqn, valves fixed", "cooling-setpoint", "tc-dqn"),
                    ("tc-ddpg, set-point fixed", "cooling-valves", "tc-ddpg")],
        "currency": "EUR",
    },
    "heating": {
        "parameters": [("occupied_setpoint", 19.0, 23.5, ""), ("setback", 12.0, 20.0, ""), ("stage_band", 0.05, 3.0, "lo"),
                       ("lead_hours", 0.0, 6.0, "lo"), ("lead_per_kelvin", 0.0, 0.5, "lo"),
                       ("split_occupied", -1.0, 1.0, "lohi"), ("split_other", -1.0, 1.0, "lohi"),
                       ("peak_setback", 0.0, 3.0, ""), ("night_charge", 0.0, 6.0, "")],
        "variants": ["heating", "heating-stage", "heating-modulating"],
        "learned": [("tc-hybrid", "heating", "tc-hybrid"), ("hybrid", "heating", "hybrid"),
                    ("tc-dqn, stages", "heating-stage", "tc-dqn"),
                    ("tc-ddpg, modulating", "heating-modulating", "tc-ddpg")],
        "currency": "c",
    },
}
EDGE = 0.01  # an optimum within this share of its range from a soft bound sits on it


def reference(bin_dir):
    return os.path.join(bin_dir, "tcrl-bench-plant-reference")


class RuleScore:
    """One tcrl-bench-plant-reference --rules-from-stdin process: a rule's mean return per
    day over the training seeds' evaluation days, and a count of the rules tried."""

    def __init__(self, bin_dir, plant, variant, seeds):
        self.process = subprocess.Popen([reference(bin_dir), "--plant", plant, "--rules-from-stdin", "--variant",
                                         variant, "--seeds", seeds, "--days", str(DAYS)],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        self.evaluations = 0

    def __call__(self, x):
        self.evaluations += 1
        self.process.stdin.write(",".join(f"{v:.6f}" for v in x) + "\n")
        return float(self.process.stdout.readline())

    def close(self):
        self.process.stdin.close()
        self.process.wait()


def on_soft_bounds(parameters, box, x):
    """The (index, side) of every parameter of x that sits on a soft bound of box."""
    hits = []
    for i, ((_, _, _, hard), (lo, hi), v) in enumerate(zip(parameters, box, x)):
        edge = EDGE * (hi - lo)
        if "lo" not in hard and v <= lo + edge:
            hits.append((i, "lo"))
        if "hi" not in hard and v >= hi - edge:
            hits.append((i, "hi"))
    return hits


def one_search(score, box, seed, args, label):
    """Differential evolution over box, then a local refinement (Nelder-Mead, within box)
    from its best: (the best rule, its training return, the global search's return)."""
    start = time.monotonic()
    found = differential_evolution(lambda x: -score(x), box, seed=seed, popsize=args.popsize, maxiter=args.maxiter,
                                   tol=1e-7, polish=False,
                                   callback=lambda xk, convergence=None: print(
                                       f"\r{label}: {score.evaluations} rules tried", end="", file=sys.stderr,
                                       flush=True))
    refined = minimize(lambda x: -score(x), found.x, method="Nelder-Mead", bounds=box,
                       options={"maxfev": args.refine_evaluations, "xatol": 1e-3, "fatol": 1e-4,
                                "initial_simplex": initial_simplex(found.x, box)})
    best_x, best = (refined.x, -refined.fun) if -refined.fun > -found.fun else (found.x, -found.fun)
    print(f"\r{label}: {score.evaluations} rules tried in {time.monotonic() - start:.0f} s, global {-found.fun:.3f}, "
          f"refined {best:.3f} per day", file=sys.stderr)
    return best_x, best, -found.fun


def initial_simplex(x, box):
    """Nelder-Mead's first simplex: x and, per parameter, a step of 5 % of its range
    (inward where x sits at a bound)."""
    points = [list(x)]
    for i, (lo, hi) in enumerate(box):
        step = 0.05 * (hi - lo)
        p = list(x)
        p[i] = x[i] + step if x[i] + step <= hi else x[i] - step
        points.append(p)
    return points


def tune_variant(args, plant, variant):
    """The tuned rule of one env variant: searched, its box widened until no optimum sits on
    a soft bound, then checked by a second, independent search on the final box."""
    parameters = plant["parameters"]
    box = [(lo, hi) for _, lo, hi, _ in parameters]
    score = RuleScore(args.bin, args.plant, variant, args.train_seeds)
    widenings = []
    for attempt in range(args.max_widenings + 1):
        x, best, global_best = one_search(score, box, args.search_seed, args, f"{variant} (box {attempt + 1})")
        hits = on_soft_bounds(parameters, box, x)
        if not hits:
            break
        if attempt == args.max_widenings:
            score.close()
            sys.exit(f"{variant}: the optimum still sits on a bound after {args.max_widenings} widenings: "
                     + ", ".join(f"{parameters[i][0]} at its {side} bound" for i, side in hits))
        for i, side in hits:
            lo, hi = box[i]
            half = 0.5 * (hi - lo)
            box[i] = (lo - half, hi) if side == "lo" else (lo, hi + half)
            widenings.append({"parameter": parameters[i][0], "side": side, "to": list(box[i])})
        print(f"{variant}: widened " + ", ".join(f"{parameters[i][0]} to [{box[i][0]:g}, {box[i][1]:g}]"
                                               for i, _ in hits), file=sys.stderr)
    x2, second, _ = one_search(score, box, args.search_seed + 1, args, f"{variant} (second search)")
    score.close()
    spread = max(abs(p - q) / (hi - lo) for p, q, (lo, hi) in zip(x, x2, box))
    first = best
    if second > best:
        x, best = x2, second
        if on_soft_bounds(parameters, box, x):
            sys.exit(f"{variant}: the second search's optimum sits on a bound of the final box; widen the box")
    return {"parameters": {name: round(float(v), 4) for (name, *_), v in zip(parameters, x)},
            "training_return": best, "evaluations": score.evaluations,
            "box": {name: list(b) for (name, *_), b in zip(parameters, box)}, "widened": widenings,
            "convergence": {"first_search": first, "second_search": second,
                            "gap": abs(first - second), "largest_parameter_difference_share_of_range": spread,
                            "global_search_before_refinement": global_best}}


def tune(args):
    plant = PLANTS[args.plant]
    rules = {variant: tune_variant(args, plant, variant) for variant in plant["variants"]}
    out = {"plant": args.plant, "train_seeds": args.train_seeds, "days_per_seed": DAYS, "search": {
        "method": "scipy.optimize.differential_evolution, then Nelder-Mead from its best; a soft bound an "
                  "optimum sits on is moved out by half the range and the search run again; then a second "
                  "search from another seed on the final box",
        "seed": args.search_seed, "second_seed": args.search_seed + 1, "popsize": args.popsize,
        "maxiter": args.maxiter, "refine_evaluations": args.refine_evaluations}, "rules": rules}
    with open(args.rules, "w") as f:
        json.dump(out, f, indent=1)
    for variant, rule in rules.items():
        c = rule["convergence"]
        print(f"{variant}: {rule['training_return']:.3f} per day on the training seeds; searches "
              f"{c['first_search']:.3f} and {c['second_search']:.3f} (apart {c['gap']:.3f}, parameters within "
              f"{100 * c['largest_parameter_difference_share_of_range']:.1f} % of their ranges); widened: "
              f"{', '.join(w['parameter'] + ' ' + w['side'] for w in rule['widened']) or 'none'}")


def reference_runs(bin_dir, plant, controller, seeds, variant, rule=None, grid_step=0.1):
    cmd = [reference(bin_dir), "--plant", plant, "--controller", controller, "--seeds", seeds, "--days", str(DAYS),
           "--variant", variant, "--grid-step", str(grid_step)]
    if rule is not None:
        cmd += ["--rule", ",".join(str(rule[name]) for name, *_ in PLANTS[plant]["parameters"])]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return {r["seed"]: r for r in map(json.loads, done.stdout.splitlines())}


def forecast_mpc_runs(args, seeds, variant, wanted):
    """The forecast MPC's runs by seed: from --forecast-mpc-from (a file of them by seed, as
    bench/results/PLANT_forecast_mpc.json; it depends on neither the rules nor learning, and
    takes minutes a seed), for the seeds of wanted, else run now."""
    if not args.forecast_mpc_from:
        return reference_runs(args.bin, args.plant, "forecast-mpc", seeds, variant, grid_step=args.grid_step)
    try:
        with open(args.forecast_mpc_from) as f:
            runs = {int(seed): run for seed, run in json.load(f).items()}
    except (OSError, ValueError, AttributeError) as e:
        sys.exit(f"--forecast-mpc-from {args.forecast_mpc_from}: not a file of forecast MPC runs by seed: {e}")
    missing = [s for s in wanted if s not in runs]
    if missing or any(runs[s]["plant"] != args.plant or runs[s]["days"] != DAYS for s in wanted):
        sys.exit(f"--forecast-mpc-from {args.forecast_mpc_from}: no {args.plant} forecast MPC run of {DAYS} days "
                 f"for seeds {missing or wanted}")
    return {s: runs[s] for s in wanted}


def rule_flags(plant, rule):
    """tcrl-train's flags that make a tuned rule ({name: value}) the incumbent of --residual."""
    return ("--residual", "--rule", ",".join(str(rule[name]) for name, *_ in PLANTS[plant]["parameters"]))


def learned_run(bin_dir, env, algo, seed, steps, preset, settings=(), flags=()):
    cmd = [os.path.join(bin_dir, "tcrl-train"), "--env", env, "--algo", algo, "--seed", str(seed), "--steps",
           str(steps), "--eval-episodes", str(DAYS), "--preset", preset, "--json", "--quiet", *flags]
    cmd += [x for setting in settings for x in ("--set", setting)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    summary = json.loads(done.stdout.strip().splitlines()[-1])["summary"]
    totals = summary["eval_totals"]
    return {"return": summary["eval_mean_return"], "energy_kwh": totals["energy_kwh"], "cost": totals["cost"],
            "violation_kh": totals["violation_kh"], "wall_s": summary["wall_s"]}


def train_all(bin_dir, jobs, runs):
    """Runs learned_run for every {key: (env, algo, seed, steps, preset, settings, flags)} of runs,
    jobs at a time, with a progress count on stderr; returns {key: its result}."""
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        futures = {key: pool.submit(learned_run, bin_dir, *run) for key, run in runs.items()}
        for done, _ in enumerate(concurrent.futures.as_completed(futures.values()), 1):
            print(f"\r{done}/{len(futures)} training runs", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    return {key: future.result() for key, future in futures.items()}


def report(args):
    with open(args.rules) as f:
        tuned = json.load(f)
    seeds, plant = args.seeds, PLANTS[args.plant]
    whole = plant["variants"][0]
    rule_of = {v: reference_runs(args.bin, args.plant, "rule", seeds, v, tuned["rules"][v]["parameters"])
               for v in plant["variants"]}
    rows = [  # (controller, the env variant it runs, its runs by seed)
        ("simple baseline", whole, reference_runs(args.bin, args.plant, "baseline", seeds, whole)),
        ("tuned rule", whole, rule_of[whole]),
        ("oracle", whole, reference_runs(args.bin, args.plant, "oracle", seeds, whole, grid_step=args.grid_step)),
        ("forecast MPC", whole, forecast_mpc_runs(args, seeds, whole, sorted(rule_of[whole]))),
    ] + [(f"tuned rule, {v}", v, rule_of[v]) for v in plant["variants"][1:]]
    oracle_runs = rows[2][2]
    seed_list = sorted(oracle_runs)
    budgets = [int(b) for b in args.budgets.split(",")]
    flags = {v: (*(rule_flags(args.plant, tuned["rules"][v]["parameters"]) if args.residual else ()), *args.train_flags.split())
             for v in plant["variants"]}
    learned = train_all(args.bin, args.jobs, {(label, steps, seed): (env, algo, seed, steps, args.preset, (), flags[env])
                                              for label, env, algo in plant["learned"] for steps in budgets
                                              for seed in seed_list})
    on_rule = ", on the tuned rule" if args.residual else ""
    for label, env, algo in plant["learned"]:
        for steps in budgets:
            rows.append((f"{label}{on_rule}, {steps} steps", env, {s: learned[(label, steps, s)] for s in seed_list}))

    print(f"held-out seeds {seeds}, {DAYS} greedy days each; learned: --preset {args.preset}"
          f"{', --residual on the tuned rule of its variant' if args.residual else ''}"
          f"{', tcrl-train ' + args.train_flags if args.train_flags else ''}, no other setting; "
          f"rules tuned on seeds {tuned['train_seeds']}\n")
    print(f"| controller | return/day | cost {plant['currency']}/day | energy kWh/day | violation K.h/day | "
          "beats the tuned rule of its variant | gap closed, tuned rule -> oracle (median) |")
    print("|---|---|---|---|---|---|---|")
    for name, variant, by_seed in rows:
        values = [by_seed[s] for s in seed_list]
        med = lambda key: statistics.median(v[key] for v in values)
        rule = rule_of[variant]
        beats = "-" if by_seed is rule else \
            f"{sum(by_seed[s]['return'] > rule[s]['return'] for s in seed_list)}/{len(seed_list)}"
        closed = "-"
        if variant == whole:
            shares = [(by_seed[s]["return"] - rule[s]["return"]) / (oracle_runs[s]["return"] - rule[s]["return"])
                      for s in seed_list]
            closed = f"{100 * statistics.median(shares):.0f} %"
        print(f"| {name} | {med('return'):.2f} | {med('cost'):.2f} | {med('energy_kwh'):.0f} | "
              f"{med('violation_kh'):.3f} | {beats} | {closed} |")
    oracle = [oracle_runs[s] for s in seed_list]
    print(f"\noracle grid: its table's estimate of the best day is {statistics.median(o['table_cost'] for o in oracle):.2f} "
          f"{plant['currency']}/day in median against {statistics.median(-o['return'] for o in oracle):.2f} run on the plant")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({name: {str(s): v for s, v in by_seed.items()} for name, _, by_seed in rows}, f, indent=1)


def split_try(tokens, flags):
    """A --try's tokens as (settings, flags): key=value tokens are settings (--set); a token
    starting with -- is a tcrl-train flag, with the tokens up to the next setting or flag as
    its values."""
    settings, extra = [], []
    for token in tokens:
        if token.startswith("--") or (extra and "=" not in token):
            extra.append(token)
        else:
            settings.append(token)
    return settings, (*flags, *extra)


def ablate(args):
    """Each --try (a set of settings) for one learned variant on the training seeds, against
    the tuned rule of its variant: mean and median return, and wins."""
    with open(args.rules) as f:
        tuned = json.load(f)
    variants = {v[0]: v for v in PLANTS[args.plant]["learned"]}
    if args.variant not in variants:
        sys.exit(f"--variant {args.variant!r} is not a learned variant of the {args.plant} plant: expected one of "
                 + ", ".join(map(repr, variants)))
    label, env, algo = variants[args.variant]
    rule = reference_runs(args.bin, args.plant, "rule", args.seeds, env, tuned["rules"][env]["parameters"])
    seed_list = sorted(rule)
    tries = [t.split() if t else [] for t in args.tries]
    flags = rule_flags(args.plant, tuned["rules"][env]["parameters"]) if args.residual else ()
    learned = train_all(args.bin, args.jobs, {(i, s): (env, algo, s, args.steps, args.preset, *split_try(t, flags))
                                              for i, t in enumerate(tries) for s in seed_list})
    print(f"{label}{', --residual on the tuned rule' if args.residual else ''}, seeds {args.seeds}, "
          f"{args.steps} steps, --preset {args.preset}; tuned rule median "
          f"{statistics.median(rule[s]['return'] for s in seed_list):.2f}\n")
    print("| settings | median return | mean return | violation K.h/day | beats the tuned rule |")
    print("|---|---|---|---|---|")
    for i, t in enumerate(tries):
        runs = [learned[(i, s)] for s in seed_list]
        wins = sum(r["return"] > rule[s]["return"] for r, s in zip(runs, seed_list))
        print(f"| {' '.join(t) or '(preset only)'} | {statistics.median(r['return'] for r in runs):.2f} | "
              f"{statistics.mean(r['return'] for r in runs):.2f} | "
              f"{statistics.median(r['violation_kh'] for r in runs):.3f} | {wins}/{len(seed_list)} |")


def at_least(low):
    """An argparse type: an integer of at least low."""
    def parse(text):
        value = int(text)
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} is less than {low}")
        return value
    return parse


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--plant", default="cooling", choices=sorted(PLANTS))
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("tune", help="search the rules on training seeds")
    t.add_argument("--train-seeds", default="1-20")
    t.add_argument("--search-seed", type=int, default=0)
    t.add_argument("--popsize", type=int, default=15)
    t.add_argument("--maxiter", type=int, default=60)
    t.add_argument("--refine-evaluations", type=at_least(1), default=3000, help="the local refinement's budget of rules")
    t.add_argument("--max-widenings", type=at_least(0), default=6,
                   help="how many times a bound an optimum sits on may be moved out before the search gives up")
    r = sub.add_parser("report", help="every controller on held-out seeds")
    r.add_argument("--seeds", default="101-110")
    r.add_argument("--budgets", default="16000,40000,84096",
                   help="training env steps (84096 and the preset's validation days: 3 years; 105120 without them)")
    r.add_argument("--preset", default="building-15min")
    r.add_argument("--jobs", type=int, default=2)
    r.add_argument("--json", help="write every run to this file")
    r.add_argument("--grid-step", type=float, default=0.1, help="the oracle's grid, K (default 0.1; coarser is faster)")
    r.add_argument("--forecast-mpc-from", help="take the forecast MPC's runs from this file "
                   "(bench/results/PLANT_forecast_mpc.json) instead of running it")
    r.add_argument("--train-flags", default="", help='more tcrl-train flags for every learned run, as --train-flags="--keep-best 0"')
    a = sub.add_parser("ablate", help="settings of one learned variant on training seeds")
    a.add_argument("--variant", default="tc-hybrid", help="a learned variant's label (tc-hybrid, hybrid, tc-dqn, ...)")
    a.add_argument("--seeds", default="1-5")
    a.add_argument("--steps", type=int, default=50000)
    a.add_argument("--preset", default="building-15min")
    a.add_argument("--try", dest="tries", action="append", default=[],
                   help='settings to try, as "dqn_gamma=0.97 ddpg_gamma=0.97", and tcrl-train flags, as '
                        '--try="--keep-best 20" (repeatable; "" is the preset alone)')
    a.add_argument("--jobs", type=int, default=2)
    for p in (r, a):
        p.add_argument("--residual", action="store_true",
                       help="learned variants correct the tuned rule of their variant (tcrl-train --residual --rule)")
    for p in (t, r, a):
        p.add_argument("--bin", default=os.path.join(HERE, "..", "build", "bin"))
        p.add_argument("--rules", help="the tuned rules' file (default bench/results/PLANT_rules.json)")
    args = parser.parse_args()
    args.rules = args.rules or os.path.join(HERE, "results", f"{args.plant}_rules.json")
    {"tune": tune, "report": report, "ablate": ablate}[args.command](args)


if __name__ == "__main__":
    main()
