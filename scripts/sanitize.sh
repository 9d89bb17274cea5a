#!/usr/bin/env bash
# Builds tcrl with sanitizers (at -O1, as they recommend) and runs tests under them. Any
# sanitizer report fails.
#   scripts/sanitize.sh address   ASan + UBSan build (clang) in build-asan/, the one
#                                 scripts/fuzz.sh uses (scripts/asan_build.sh): the codec,
#                                 nets, agents and service suites (everything a network input
#                                 reaches) and the FMU importer's (every file a user hands
#                                 tcrl-fmu), but the long learning runs and the heavy-load
#                                 test, whose code paths the short tests cover
#   scripts/sanitize.sh thread    TSan build in build-tsan/: the racing-clients, robustness
#                                 step-model, durability, CURVE and configure tests, whose
#                                 files alone it compiles (tests_service_races)
# Run scripts/setup.sh first on a fresh machine (scripts/test.sh does).
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:-}
case "$kind" in
  address)
    scripts/asan_build.sh tests_proto tests_nn tests_agents tests_service tests_fmu
    export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    for suite in tests_proto tests_nn tests_agents tests_service tests_fmu; do
      echo "== $suite under ASan + UBSan"
      began=$SECONDS
      build-asan/bin/$suite "~[learning]~[heavy]"
      echo "== $suite took $((SECONDS - began)) s"
    done
    ;;
  thread)
    cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS=-O1 -DTCRL_SANITIZE=thread >/dev/null
    cmake --build build-tsan -j "$(nproc)" --target tests_service_races  # the files of the tags below
    export TSAN_OPTIONS="suppressions=$PWD/tests/tsan.supp halt_on_error=1 second_deadlock_stack=1"
    # The heavy-session test is left out: its 512-wide nets under TSan outlast its timeouts.
    filter="[races],[robustness]~[heavy],[model],[durability],[curve],[configure]"
    # With the full suite built (scripts/build.sh), check that the race suite has every test
    # the filter picks: one with these tags in another file would go unchecked.
    if [ -x build/bin/tests_service ]; then
      if ! diff <(build/bin/tests_service "$filter" --list-test-names-only | sort) \
                <(build-tsan/bin/tests_service_races "$filter" --list-test-names-only | sort); then
        echo "sanitize.sh: a test with these tags is missing from tests_service_races; add its file to" \
             "TCRL_SERVICE_RACE_TESTS in tests/CMakeLists.txt" >&2
        exit 1
      fi
    fi
    build-tsan/bin/tests_service_races "$filter"
    ;;
  *)
    echo "usage: scripts/sanitize.sh address|thread" >&2
    exit 2
    ;;
esac
