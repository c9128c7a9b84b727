#!/usr/bin/env bash
# Builds the host library, the CLI and every test with AddressSanitizer and
# UndefinedBehaviorSanitizer (tools/sanitized_build.sh: clang, build-asan/) and runs
# the ctest suite under them. Any sanitizer report fails the run: UBSan
# halts on the first finding, LeakSanitizer is on, with suppressions only
# for third-party libraries' own leaks (tools/lsan.supp, each one explained).
#
#   [LEAKS=0] bash tools/sanitize.sh [CTEST_ARGS...]     e.g. -R unit.
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/sanitized_build.sh
# use_sigaltstack=0: LLVM inside PoCL installs its own alternate signal stack
# on the threads that build kernels, and ASan then fails to unmap its own
# when such a thread exits ("failed to deallocate ... UnsetAlternateSignalStack").
# LEAKS=0 turns LeakSanitizer off (ASan and UBSan stay on): with clang 14 its
# stop-the-world tracer crashes (SIGSEGV in the tracer) at the exit of some
# CLI processes that ran PoCL's worker threads, so .ci/run checks the CLI
# tests without it and everything else with it.
export ASAN_OPTIONS="detect_leaks=${LEAKS:-1}:use_sigaltstack=0:strict_string_checks=1"
# use_tls=0: LeakSanitizer (clang 14) misreads glibc 2.36's dynamic TLS
# vector of a thread that touched a dlopen'd library's TLS (PoCL's LLVM on
# the thread that builds programs) and its tracer dies of SIGSEGV ("Tracer
# caught signal 11" after "DTLS N at <garbage>"), in some test binaries and
# not others as the code moves. Not scanning TLS for roots avoids that
# code; the third-party per-thread data then read as leaks are suppressed
# (tools/lsan.supp). clrender keeps nothing in thread_local storage.
export LSAN_OPTIONS="suppressions=$PWD/tools/lsan.supp:print_suppressions=0:use_tls=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
ctest --test-dir "$BUILD_DIR" --output-on-failure --no-tests=error -j"$JOBS" "$@"
