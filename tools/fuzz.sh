#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/fuzz_*.cpp; clang-14 with
# -fsanitize=fuzzer,address,undefined) in the sanitized build
# (tools/sanitized_build.sh, build-asan/) and runs each for a
# bounded time from its seed corpus (tests/fuzz/corpus/<name>/). Fails on the
# first crash, sanitizer report, leak, uncaught exception or timeout; the
# input that did it is kept in build-asan/findings/ (turn it into a
# regression test).
#
#   bash tools/fuzz.sh [SECONDS_PER_TARGET]     (default 30)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-30}
source tools/sanitized_build.sh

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
