#!/usr/bin/env bash
# Installs the Debian packages, builds, and runs every test (unit, golden, learning).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)"
