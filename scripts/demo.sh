#!/usr/bin/env bash
# The main job: installs, builds, then trains TC-DQN on cart-pole until solved and
# TC-DDPG on pendulum for 20 000 steps in one process each, with progress on stderr and
# a summary of both at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh > /dev/null
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

echo "== TC-DQN on CartPole-v1, until solved (mean of last 10 returns > 490) =="
build/bin/tcrl-train --env cartpole --algo tc-dqn --seed 1 --steps 50000 --until-solved --json \
  > "$out/cartpole.jsonl"
echo "== TC-DDPG on Pendulum-v1, 20 000 steps =="
build/bin/tcrl-train --env pendulum --algo tc-ddpg --seed 1 --steps 20000 --json \
  > "$out/pendulum.jsonl"

/usr/bin/python3 - "$out/cartpole.jsonl" "$out/pendulum.jsonl" <<'PY'
import json, sys
print("\n== summary ==")
for path in sys.argv[1:]:
    s = json.loads(open(path).read().splitlines()[-1])["summary"]
    solved = f"solved at step {s['solved_at_step']}" if s["solved"] else "not solved"
    print(f"{s['env']:9} {s['algo']:8} {s['steps']:6} steps in {s['wall_s']:.2f} s "
          f"({s['env_steps_per_s']:.0f} steps/s), {s['episodes']} episodes, {solved}; "
          f"last-10 mean {s['final_mean_return']:.1f}, greedy eval mean {s['eval_mean_return']:.1f}")
PY
