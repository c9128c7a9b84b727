#!/usr/bin/env bash
# Installs what is missing, builds clrender and runs every test through ctest (kernels on PoCL's CPU
# device unless CLRENDER_DEVICE says otherwise). Fails when no test is found.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD_DIR" -j"$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure --no-tests=error -j"$(nproc)"
