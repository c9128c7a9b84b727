#!/usr/bin/env bash
# One clang build, shared by tools/sanitize.sh and tools/fuzz.sh: the host
# library, the CLI and the tests with AddressSanitizer + UBSan, and the
# libFuzzer targets (coverage instrumentation everywhere). Building it once
# instead of twice keeps CI within its time. Sourced; sets BUILD_DIR.
BUILD_DIR=${BUILD_DIR:-build-asan}
JOBS=${JOBS:-$(nproc)}
CC=${CC:-clang-14} CXX=${CXX:-clang++-14} cmake -S . -B "$BUILD_DIR" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DCLRENDER_SANITIZE=ON -DCLRENDER_BUILD_FUZZERS=ON -DCLRENDER_BUILD_BENCH=OFF >/dev/null
# BUILD_TARGETS (space-separated) builds only those (tools/fuzz.sh sets it
# from FUZZ_TARGETS); the default is everything.
targets=()
for t in ${BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$BUILD_DIR" -j"$JOBS" "${targets[@]}"
