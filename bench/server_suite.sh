#!/usr/bin/env bash
# Reproduces the server figures of bench/RESULTS.md: tcrl-loadgen against a fresh
# tcrl-server (act at 1, 4, 16, 64 clients; step at 1). Learning through the server is
# bench/heldout.py's (run by bench/learning_suite.sh). Usage: bench/server_suite.sh
# (after scripts/build.sh)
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
