#!/usr/bin/env bash
# Builds the libFuzzer targets with clang, ASan and UBSan in build-asan/ (the build
# scripts/sanitize.sh address tests in; scripts/asan_build.sh) and runs each for
# SECONDS (default 60): fuzz_request (the decoder and the request handler, seeded with
# proto/vectors), fuzz_checkpoint (checkpoint restore, seeded with tests/service/data) and
# fuzz_fmu_files (an FMU's modelDescription.xml and a map file, seeded with envs/fmu's).
# A crash, leak or sanitizer report fails. Prints each target's executions and rate.
# Run scripts/setup.sh first on a fresh machine (scripts/test.sh does).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
scripts/asan_build.sh fuzz_request fuzz_checkpoint fuzz_fmu_files
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export TMPDIR="$work"  # the files a target writes go with the rest
mkdir -p "$work/request" "$work/checkpoint" "$work/fmu_files"
cp proto/vectors/*.msgpack "$work/request/"
cp tests/service/data/*.ckpt "$work/checkpoint/"
{ cat envs/fmu/modelDescription.xml; printf '\n%%%%MAP%%%%\n'; cat envs/fmu/cooling_plant.toml; } > "$work/fmu_files/cooling"
for target in request checkpoint fmu_files; do
  echo "== fuzz_$target for $seconds s"
  max_len=65536
  [ "$target" = checkpoint ] && max_len=262144  # the seed checkpoints are 25-60 KB
  build-asan/bin/fuzz_$target -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=4096 \
      -max_len="$max_len" "$work/$target" 2>"$work/$target.log" || {
    tail -60 "$work/$target.log"
    echo "fuzz_$target failed" >&2
    exit 1
  }
  grep -E "^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)" "$work/$target.log"
done
