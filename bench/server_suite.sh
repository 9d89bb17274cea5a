#!/usr/bin/env bash
# Reproduces the server figures of bench/RESULTS.md: tcrl-loadgen against a fresh
# tcrl-server (act at 1, 4, 16, 64 clients; step at 1), then learning through the server
# with the async learner (pendulum TC-DDPG 20 000 steps, seeds 1-5; cart-pole TC-DQN until
# solved, seeds 1-10 because async runs vary), each with its own server. Usage: bench/server_suite.sh  (after scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
B=build/bin

source bench/server.sh

echo "## tcrl-loadgen (5 rounds of 1 s on the server then 1 s on a raw echo in the same process; medians)"
for op_clients in "act 1" "step 1" "act 4" "act 16" "act 64"; do
  set -- $op_clients
  start_server
  "$B/tcrl-loadgen" --endpoint "$endpoint" --op "$1" --clients "$2" 2>/dev/null
  stop_server
done

echo "## learning through tcrl-server (async learner)"
for seed in 1 2 3 4 5; do
  start_server
  "$B/tcrl-pendulum" --endpoint "$endpoint" --algo tc-ddpg --seed $seed --steps 20000 --json --quiet | tail -1 |
    /usr/bin/python3 -c 'import json,sys; s=json.load(sys.stdin)["summary"]; print(json.dumps({k: s[k] for k in ("env","algo","seed","steps","wall_s","final_mean_return","eval_mean_return","updates")}))'
  stop_server
done
for seed in 1 2 3 4 5 6 7 8 9 10; do
  start_server
  "$B/tcrl-cartpole" --endpoint "$endpoint" --algo tc-dqn --seed $seed --steps 50000 --until-solved --json --quiet | tail -1 |
    /usr/bin/python3 -c 'import json,sys; s=json.load(sys.stdin)["summary"]; print(json.dumps({k: s[k] for k in ("env","algo","seed","steps","wall_s","solved","solved_at_step","eval_mean_return","updates")}))'
  stop_server
done
