#!/usr/bin/env bash
# The main job: installs, builds, starts tcrl-server on a free loopback port, and lets the
# bundled env clients learn through it: TC-DQN on cart-pole until solved, and TC-DDPG on
# pendulum for 20 000 steps fed by two env processes (two actor streams of one session),
# TC-DQN on a pure-Python cart-pole driven by the tcrl Python package, whose learning
# curve is saved to build/demo/python-cartpole.png, and TC-hybrid on the cooling plant
# (a chiller set-point and two valves, raw °C/kW/€ signals) beside the plant's simple
# baseline, its tuned rule (bench/results/cooling_rules.json) and its oracle on the same days,
# mpc on the same plant (a plant model it learns, and a plan with the plant's forecast),
# and the same plant as an FMU (build/fmu/cooling_plant.fmu) learning through tcrl-fmu and
# its map, its greedy policy exported to build/demo/cooling-fmu.onnx, and mpc on a heat-pump
# zone FMU driven by a weather file (build/fmu/zone_heat_pump.fmu) beside its map's plain
# thermostat and a tuned one (bench/results/zone_fmu/thermostat_search.json).
# Progress goes to stderr; a summary of every run is printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh > /dev/null
B=build/bin
out=$(mktemp -d)

coproc SERVER { exec "$B/tcrl-server" --endpoint 'tcp://127.0.0.1:*' --state-dir "$out/state" --log-level warn; }
server_pid=$SERVER_PID
trap 'kill -TERM $server_pid 2>/dev/null || true; rm -rf "$out"' EXIT
read -r line <&"${SERVER[0]}"
endpoint=${line##* }
echo "== $line"

echo "== TC-DQN on CartPole-v1 through the server, until solved (mean of last 10 returns > 490), keeping the best policy"
"$B/tcrl-cartpole" --endpoint "$endpoint" --algo tc-dqn --seed 1 --until-solved --keep-best 10 --validation-episodes 10 --json > "$out/cartpole.jsonl"

echo "== TC-DDPG on Pendulum-v1 through the server: two env processes feed one session, 10 000 steps each"
session=$("$B/tcrl-pendulum" --endpoint "$endpoint" --algo tc-ddpg --seed 1 --create-only)
"$B/tcrl-pendulum" --endpoint "$endpoint" --session "$session" --actor a --seed 1 --steps 10000 --json > "$out/pendulum-a.jsonl" &
actor_a=$!
"$B/tcrl-pendulum" --endpoint "$endpoint" --session "$session" --actor b --seed 2 --steps 10000 --json > "$out/pendulum-b.jsonl"
wait "$actor_a"

echo "== TC-hybrid on the cooling plant through the server: a set-point and two valves, 20 000 steps (208 days)"
"$B/tcrl-cooling" --endpoint "$endpoint" --algo tc-hybrid --seed 1 --steps 20000 --eval-episodes 5 --json > "$out/cooling.jsonl"
"$B/tcrl-cooling" --baseline --seed 1 --eval-episodes 5 --json --quiet > "$out/cooling-baseline.jsonl" 2>/dev/null
rule=$(/usr/bin/python3 -c 'import json,sys; print(",".join(str(v) for v in json.load(open(sys.argv[1]))["rules"]["cooling"]["parameters"].values()))' bench/results/cooling_rules.json)
"$B/tcrl-bench-plant-reference" --controller rule --rule "$rule" --seeds 1 > "$out/cooling-rule.jsonl"
"$B/tcrl-bench-plant-reference" --controller oracle --seeds 1 > "$out/cooling-oracle.jsonl"

echo "== mpc on the cooling plant through the server: a plant model learned from its own steps, a day-ahead plan with the plant's forecast, 14 days from nothing"
"$B/tcrl-cooling" --endpoint "$endpoint" --algo mpc --preset building-15min --seed 1 --steps 1344 --eval-episodes 5 \
  --json > "$out/cooling-mpc.jsonl"

echo "== TC-hybrid on the cooling plant as an FMI 2.0 FMU, through tcrl-fmu and its map file: the same 20 000 steps"
"$B/tcrl-fmu" --fmu build/fmu/cooling_plant.fmu --map envs/fmu/cooling_plant.toml --endpoint "$endpoint" \
  --seed 1 --steps 20000 --eval-episodes 5 --json > "$out/cooling-fmu.jsonl"
fmu_session=$(/usr/bin/python3 -c 'import json,sys; print(json.loads(open(sys.argv[1]).read().splitlines()[-1])["summary"]["session"])' "$out/cooling-fmu.jsonl")
mkdir -p build/demo
PYTHONPATH=clients/python /usr/bin/python3 -m tcrl --endpoint "$endpoint" export "$fmu_session" build/demo/cooling-fmu.onnx > /dev/null

echo "== mpc on a heat-pump zone FMU whose weather, price and occupancy come from a CSV (its map's [boundary]), 7 days from nothing"
"$B/tcrl-fmu" --fmu build/fmu/zone_heat_pump.fmu --map envs/fmu/zone_heat_pump.toml --endpoint "$endpoint" \
  --algo mpc --preset building-15min --seed 1 --steps 672 --eval-episodes 5 --json > "$out/zone-mpc.jsonl"
"$B/tcrl-fmu" --fmu build/fmu/zone_heat_pump.fmu --map envs/fmu/zone_heat_pump.toml --baseline --seed 1 \
  --eval-episodes 5 --json --quiet > "$out/zone-plain.jsonl" 2>/dev/null
tuned_map=$(/usr/bin/python3 -c 'import json, sys; sys.path.insert(0, "bench"); import zone_fmu_runs as z
print(z.map_with("envs/fmu/zone_heat_pump.toml", json.load(open("bench/results/zone_fmu/thermostat_search.json"))["formula"], sys.argv[1]))' "$out")
"$B/tcrl-fmu" --fmu build/fmu/zone_heat_pump.fmu --map "$tuned_map" --baseline --seed 1 \
  --eval-episodes 5 --json --quiet > "$out/zone-tuned.jsonl" 2>/dev/null
sed -i 's/"controller":"baseline"/"controller":"tuned thermostat"/' "$out/zone-tuned.jsonl"

echo "== TC-DQN on a pure-Python cart-pole, driven by the tcrl Python package, until solved"
export PYTHONPATH=clients/python
/usr/bin/python3 clients/python/examples/cartpole.py --endpoint "$endpoint" --seed 1 > "$out/python-cartpole.txt" || true
python_session=$(awk '/^session /{sub(":", "", $2); print $2}' "$out/python-cartpole.txt")
/usr/bin/python3 clients/python/examples/plot_learning_curve.py "$python_session" build/demo/python-cartpole.png \
  --endpoint "$endpoint" > /dev/null

/usr/bin/python3 - "$out"/cartpole.jsonl "$out"/pendulum-a.jsonl "$out"/pendulum-b.jsonl "$out"/cooling.jsonl \
    "$out"/cooling-mpc.jsonl "$out"/cooling-fmu.jsonl "$out"/cooling-baseline.jsonl "$out"/cooling-rule.jsonl "$out"/cooling-oracle.jsonl \
    "$out"/zone-plain.jsonl "$out"/zone-tuned.jsonl "$out"/zone-mpc.jsonl <<'PY'
import json, sys
print("\n== summary")
for path in sys.argv[1:]:
    last = json.loads(open(path).read().splitlines()[-1])
    if "controller" in last and "summary" not in last:  # a reference controller of the cooling plant
        who = {"rule": "tuned rule", "oracle": "oracle (knows the day)"}[last["controller"]]
        print(f"cooling   {who}: greedy day {last['return']:.1f} (cost {last['cost']:.1f} EUR, "
              f"{last['energy_kwh']:.0f} kWh, comfort violation {last['violation_kh']:.2f} K.h per day)")
        continue
    s = last["summary"]
    if s["env"] == "cooling":
        t = s["eval_totals"]
        who = "simple baseline" if s.get("controller") == "baseline" else f"{s['algo']} after {s['steps']} steps"
        print(f"cooling   {who}: greedy day {s['eval_mean_return']:.1f} (cost {t['cost']:.1f} EUR, "
              f"{t['energy_kwh']:.0f} kWh, comfort violation {t['violation_kh']:.2f} K.h per day)")
        continue
    if s["env"] == "fmu-cooling_plant":
        t = s["eval_totals"]
        print(f"cooling   {s['algo']} through tcrl-fmu and cooling_plant.fmu after {s['steps']} steps: greedy day "
              f"{s['eval_mean_return']:.1f} (cost {t['cost']:.1f} EUR, {t['energy']:.0f} kWh, comfort violation "
              f"{t['violation']:.2f} K.h per day); policy exported to build/demo/cooling-fmu.onnx")
        continue
    if s["env"] == "fmu-zone_heat_pump":
        t = s["eval_totals"]
        who = {"baseline": "the map's plain thermostat", "tuned thermostat": "a tuned thermostat"}.get(
            s.get("controller"), f"{s['algo']} after {s['steps'] // 96} days")
        print(f"zone FMU  {who}: greedy day {s['eval_mean_return']:.2f} (cost {t['cost']:.2f} EUR, "
              f"{t['energy']:.1f} kWh, discomfort {t['discomfort']:.3f} K.h per day)")
        continue
    if s["env"] == "cartpole":
        solved = f"solved at step {s['solved_at_step']}" if s["solved"] else "not solved"
        if s.get("kept_best"):
            solved += (f", kept the best policy (validation mean {s['kept_best']['validation_return']:.1f} at "
                       f"episode {s['kept_best']['episode']})")
    else:
        solved = (f"last-10 mean reached -200 at step {s['solved_at_step']}" if s["solved"]
                  else "last-10 mean never reached -200")
    print(f"{s['env']:9} {s['algo']:8} actor {s['actor']:<14} {s['steps']:6} steps in {s['wall_s']:.2f} s "
          f"({s['env_steps_per_s']:.0f} steps/s), {s['episodes']} episodes, {solved}; last-10 mean "
          f"{s['final_mean_return']:.1f}, greedy eval mean {s['eval_mean_return']:.1f}; session "
          f"{s['session']}: {s['session_env_steps']} env steps, {s['updates']} gradient steps")
PY
echo "python    $(cat "$out/python-cartpole.txt")"
echo "          learning curve: build/demo/python-cartpole.png"
kill -TERM "$server_pid"
wait "$server_pid" || true
echo "== server stopped; its sessions were checkpointed to the state dir on the way out"
