#!/usr/bin/env bash
# Installs the Debian packages, builds, and runs every test (unit, golden, learning), then
# the sanitizer runs: ASan + UBSan and ThreadSanitizer builds of the suites a network input
# reaches (scripts/sanitize.sh), and a minute of libFuzzer on each of the request handler
# and checkpoint restore (scripts/fuzz.sh). About 37 minutes on a 2-core machine, most of
# it building. Each stage prints how long it took.
set -euo pipefail
cd "$(dirname "$0")/.."
started=$SECONDS
stage() {
  local began=$SECONDS
  echo "== test.sh: $*"
  "$@"
  echo "== test.sh: $* took $((SECONDS - began)) s ($((SECONDS - started)) s in all)"
}
stage scripts/setup.sh
stage scripts/build.sh
stage ctest --test-dir build --output-on-failure -j "$(nproc)"
stage scripts/sanitize.sh address
stage scripts/sanitize.sh thread
stage scripts/fuzz.sh 60
