#!/usr/bin/env bash
# Reproduces the learning figures of bench/RESULTS.md: medians over seeds 1-5, one run
# at a time (wall times are not shared with a neighbour), plus the gradient-step rates.
# Usage: bench/learning_suite.sh   (after scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
L=bench/learning.py
echo "## gradient steps per second (default nets, tcrl-bench-gradient-steps)"
build/bin/tcrl-bench-gradient-steps --steps 5000 --repeats 5
echo "## cart-pole, until solved, 50 000-step budget"
$L --env cartpole --algo tc-dqn --seeds 1-5 --until-solved
$L --env cartpole --algo dqn --seeds 1-5 --until-solved
echo "## pendulum, 15 000 and 20 000 steps"
for steps in 15000 20000; do
  $L --env pendulum --algo tc-ddpg --seeds 1-5 --steps $steps
  $L --env pendulum --algo ddpg --seeds 1-5 --steps $steps
done
echo "## TC against target-copy period, cart-pole, seeds 1-10"
for every in 30 100; do
  $L --env cartpole --algo tc-dqn --seeds 1-10 --until-solved --set target_every=$every | tail -1
  $L --env cartpole --algo dqn --seeds 1-10 --until-solved --set target_every=$every | tail -1
done
