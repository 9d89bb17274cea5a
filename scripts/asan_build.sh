#!/usr/bin/env bash
# Configures build-asan/ (clang, ASan + UBSan at -O1, the libFuzzer targets on) and builds
# the targets given. scripts/sanitize.sh address builds the test suites in it and
# scripts/fuzz.sh the fuzz targets, so the instrumented libraries are compiled once for
# both. A build-asan/ configured with another compiler is made afresh.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -f build-asan/CMakeCache.txt ] && ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++$' build-asan/CMakeCache.txt; then
  echo "asan_build.sh: build-asan/ was configured with another compiler; making it afresh"
  rm -rf build-asan
fi
cmake -S . -B build-asan -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
      -DCMAKE_CXX_FLAGS=-O1 -DTCRL_SANITIZE=address,undefined -DTCRL_FUZZ=ON >/dev/null
cmake --build build-asan -j "$(nproc)" --target "$@"
