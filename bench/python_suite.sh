#!/usr/bin/env bash
# Reproduces the Python package's figures of bench/RESULTS.md: bench/python_client.py
# (package against bare pyzmq, Python against C++ training rate), then the pure-Python
# cart-pole example until solved, seeds 1-5, each against a fresh async server.
# Usage: bench/python_suite.sh  (after scripts/build.sh; about 2 minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
B=build/bin
source bench/server.sh

echo "## bench/python_client.py"
/usr/bin/python3 bench/python_client.py --bin-dir "$B"

echo "## clients/python/examples/cartpole.py until solved (async learner), seeds 1-5"
for seed in 1 2 3 4 5; do
  start_server
  PYTHONPATH=clients/python /usr/bin/python3 clients/python/examples/cartpole.py --endpoint "$endpoint" \
    --seed $seed --eval-episodes 10 2>/dev/null || true
  stop_server
done
