#!/usr/bin/env bash
# A/B of two clrender_bench binaries (or one binary and two kernel folders)
# in one run: interleaved rounds in alternating order, and a table of medians
# and the ratio B / A per benchmark (tools/bench/ab_summary.py).
#
#   bash tools/bench/ab.sh A_BENCH B_BENCH [ROUNDS] [FILTER] [OUT_DIR]
#
# A_BENCH / B_BENCH: a clrender_bench binary, or BINARY@KERNEL_DIR to load
# that binary's kernels from a folder (CLRENDER_KERNEL_DIR). ROUNDS default
# 5; FILTER a --benchmark_filter regex (default: the issue-13 set, post- and
# pre-integrated scale-invariant at 256^3 and 512^3). Quote medians and
# ratios, never single runs: the machine is shared and noisy.
set -euo pipefail
cd "$(dirname "$0")/../.."
A=$1
B=$2
ROUNDS=${3:-5}
FILTER=${4:-'BM_Raymarch/(post|pre)_scale_invariant_uint16/n:(256|512)/table:0/lanes:0'}
OUT=${5:-$(mktemp -d)}
mkdir -p "$OUT"
run() {  # run SPEC OUTFILE
  local bin=${1%@*} dir=""
  [[ $1 == *@* ]] && dir=${1#*@}
  CLRENDER_KERNEL_DIR="$dir" "$bin" --benchmark_filter="$FILTER" \
    --benchmark_out="$2" --benchmark_out_format=json >/dev/null 2>>"$OUT/log.txt"
}
# Alternating order (A B, then B A, ...): whichever runs second in a round
# may find the machine in another state (clocks, caches), so neither side
# always does.
for r in $(seq 1 "$ROUNDS"); do
  echo "ab: round $r of $ROUNDS" >&2
  if (( r % 2 )); then
    run "$A" "$OUT/a_$r.json"
    run "$B" "$OUT/b_$r.json"
  else
    run "$B" "$OUT/b_$r.json"
    run "$A" "$OUT/a_$r.json"
  fi
done
python3 tools/bench/ab_summary.py "$OUT"
