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
#   FUZZ_RUNS=N bash tools/fuzz.sh              (N inputs per target, fixed seed)
#
# The timed form explores: each run mutates differently and for as long as
# the machine allows, so it is for hunting new bugs. FUZZ_RUNS replays the
# seeds (every regression_* input a hunt found) and then N mutations starting
# from seed 1 with an empty working corpus: the same start and budget on every
# machine, which is what CI uses. (Coverage feedback still lets later inputs
# drift slightly between runs; the seeds' replay is exact.)
#
#   FUZZ_TARGETS="dicom nifti" bash tools/fuzz.sh   (only these targets, built alone)
#
# fuzz_dicom gets the same fixed-seed mutations as the others. GDCM (Debian
# keeps its assertions on) sees only what the reader has checked first: the
# structure walk (host/io/dicom_structure.cpp: lengths, nesting, delimiters,
# and the VR of every attribute read as a typed value) and the reader's own
# checks of the pixel module; GDCM's PixmapReader, which asserted on
# attributes of an unexpected VR or a palette without its tables, is not
# used. Which inputs the mutations reach depends on the build's code layout
# (the same commit in two folders drifts apart after a few thousand inputs),
# so the run was checked clean from more than one checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-30}
if [[ -n "${FUZZ_RUNS:-}" ]]; then
  budget=(-seed=1 -runs="$FUZZ_RUNS")
  budget_text="$FUZZ_RUNS inputs from seed 1"
else
  budget=(-max_total_time="$SECONDS_EACH")
  budget_text="${SECONDS_EACH}s"
fi
if [[ -n "${FUZZ_TARGETS:-}" ]]; then
  BUILD_TARGETS=""
  for t in $FUZZ_TARGETS; do BUILD_TARGETS+=" fuzz_$t"; done
fi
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
  if [[ -n "${FUZZ_RUNS:-}" ]]; then
    rm -rf "$corpus"  # the same start every time
  fi
  mkdir -p "$corpus"
  if [[ -n "${FUZZ_TARGETS:-}" && " $FUZZ_TARGETS " != *" ${name#fuzz_} "* ]]; then
    continue
  fi
  run_budget=("${budget[@]}")
  run_text=$budget_text
  echo "fuzz.sh: $name for $run_text (seeds: $seeds)"
  # stdin from /dev/null: a detached header naming /dev/stdin must not block.
  if ! "$BUILD_DIR/tests/fuzz/$name" "${run_budget[@]}" -timeout=10 -rss_limit_mb=2048 \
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
