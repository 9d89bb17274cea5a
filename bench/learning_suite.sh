#!/usr/bin/env bash
# Reproduces the learning figures of bench/RESULTS.md (after scripts/build.sh):
# the gradient-step rates, the defaults over the tuning seeds 1-30 in process, the
# defaults on the held-out seeds 101-130 in process and through tcrl-server (bench/heldout.py),
# and the side-by-side wall times of 20 000 pendulum steps. About 15 minutes on 2 cores.
# The paper's experiment is bench/paper/paper.py (about 50 minutes; see results/paper.md).
set -euo pipefail
cd "$(dirname "$0")/.."
L=bench/learning.py
echo "## gradient steps per second (default nets, tcrl-bench-gradient-steps)"
build/bin/tcrl-bench-gradient-steps --steps 5000 --repeats 5
echo "## the defaults over the tuning seeds 1-30, in process"
$L --env cartpole --algo tc-dqn --seeds 1-30 --until-solved --jobs 2 | tail -1
$L --env cartpole --algo dqn --seeds 1-30 --until-solved --jobs 2 | tail -1
$L --env pendulum --algo tc-ddpg --seeds 1-30 --steps 20000 --eval-episodes 100 --jobs 2 | tail -1
$L --env pendulum --algo ddpg --seeds 1-30 --steps 20000 --eval-episodes 100 --jobs 2 | tail -1
echo "## the defaults on the held-out seeds 101-130, in process and through tcrl-server"
bench/heldout.py --runs "$(mktemp -d)" 2>/dev/null
echo "## 20 000 pendulum steps, no evaluation, side by side"
bench/side_by_side.py --rounds 5 \
  "build/bin/tcrl-train --env pendulum --algo tc-ddpg --steps 20000 --eval-episodes 0 --quiet" \
  "build/bin/tcrl-train --env pendulum --algo ddpg --steps 20000 --eval-episodes 0 --quiet"
