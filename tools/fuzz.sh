#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/fuzz_*.cpp; clang-14 with
# -fsanitize=fuzzer,address,undefined) in build-fuzz/ and runs each for a
# bounded time from its seed corpus (tests/fuzz/corpus/<name>/). Fails on the
# first crash, sanitizer report, leak, uncaught exception or timeout; the
# input that did it is kept in build-fuzz/findings/ (turn it into a
# regression test).
#
#   bash tools/fuzz.sh [SECONDS_PER_TARGET]     (default 30)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-30}
BUILD_DIR=${BUILD_DIR:-build-fuzz}
JOBS=${JOBS:-$(nproc)}
CC=${CC:-clang-14} CXX=${CXX:-clang++-14} cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCLRENDER_BUILD_FUZZERS=ON -DCLRENDER_BUILD_TESTS=OFF -DCLRENDER_BUILD_BENCH=OFF >/dev/null
cmake --build "$BUILD_DIR" -j"$JOBS"

# teem's gzip reader leaks its gzFile on decoding errors (tools/lsan.supp).
export LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1"
findings="$BUILD_DIR/findings"
mkdir -p "$findings"
status=0
for source in tests/fuzz/fuzz_*.cpp; do
  name=$(basename "$source" .cpp)
  seeds="tests/fuzz/corpus/${name#fuzz_}"
  corpus="$BUILD_DIR/corpus/${name#fuzz_}"  # grows between runs; the seeds stay small
  mkdir -p "$corpus"
  echo "fuzz.sh: $name for ${SECONDS_EACH}s (seeds: $seeds)"
  # stdin from /dev/null: a detached header naming /dev/stdin must not block.
  if ! "$BUILD_DIR/tests/fuzz/$name" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
      -max_len=4096 -print_final_stats=1 -artifact_prefix="$findings/$name-" "$corpus" "$seeds" \
      </dev/null >"$BUILD_DIR/$name.log" 2>&1; then
    echo "fuzz.sh: $name FAILED; log $BUILD_DIR/$name.log, input in $findings/" >&2
    tail -n 40 "$BUILD_DIR/$name.log" >&2
    status=1
  else
    grep -E "^stat::number_of_executed_units|^stat::new_units_added" "$BUILD_DIR/$name.log" |
      sed "s/^/  /"
  fi
done
exit $status
