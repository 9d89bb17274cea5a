#!/usr/bin/env bash
# Installs the Debian packages, builds, and runs every test (unit, golden, learning), then
# the sanitizer runs: ASan + UBSan and ThreadSanitizer builds of the suites a network input
# reaches (scripts/sanitize.sh), and a minute of libFuzzer on each of the request handler
# and checkpoint restore (scripts/fuzz.sh). About 30 minutes on a 2-core machine, most of
# it building.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)"
scripts/sanitize.sh address
scripts/sanitize.sh thread
scripts/fuzz.sh 60
