#!/usr/bin/env bash
# Builds tools/metaimage_parity (the MetaIO reader of before against the
# library's own) by hand against BUILD_DIR's library and runs it on the
# given files and folders:
#   BUILD_DIR=build bash tools/metaimage_parity/run.sh [--record TABLE] FILE|DIR...
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD_DIR=${BUILD_DIR:-build}
out="$BUILD_DIR/metaimage_parity"
c++ -std=c++17 -O1 -Iinclude -Ihost -I/usr/include/ITK-5.2 \
  tools/metaimage_parity/main.cpp tools/metaimage_parity/metaio_reader.cpp \
  "$BUILD_DIR/host/libclrender.a" -lITKMetaIO-5.2 -lteem -lniftiio -lznz -lz \
  $(pkg-config --libs OpenImageIO) -lOpenCL -o "$out"
"$out" "$@"
