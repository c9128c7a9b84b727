#!/usr/bin/env bash
# Loading benchmark (issue 18): the time from the command to the first
# 64x64 image of a raw uint16 volume, and the process's peak resident
# memory, for a 64^3 volume (start-up) and an N^3 one (default 1024^3,
# 2 GiB), against the time of `cat FILE > /dev/null` on a warm cache.
#   bash tools/bench/loading.sh [BINARY ...]   (default build/tools/clrender)
# Several binaries are measured in the same run, interleaved (an A/B).
# ROUNDS (default 3) runs each; medians are printed. The volumes are
# written once into $LOADING_DIR (default /tmp/clrender_loading).
set -euo pipefail
cd "$(dirname "$0")/../.."
N=${N:-1024}
ROUNDS=${ROUNDS:-3}
DIR=${LOADING_DIR:-/tmp/clrender_loading}
BINS=("$@")
[ ${#BINS[@]} -gt 0 ] || BINS=(build/tools/clrender)
mkdir -p "$DIR"
for n in 64 "$N"; do
  f="$DIR/v$n.raw"
  [ -f "$f" ] && [ "$(stat -c %s "$f")" -eq $((n * n * n * 2)) ] && continue
  # A sphere-like ramp, written slice by slice (numpy from Debian: the
  # system Python, PYTHON to choose another).
  "${PYTHON:-/usr/bin/python3}" - "$n" "$f" <<'PY'
import sys
import numpy as np
n, out = int(sys.argv[1]), sys.argv[2]
x = np.linspace(-1, 1, n, dtype=np.float32)
with open(out, "wb") as f:
    for z in x:
        r = np.sqrt(x[None, :] ** 2 + x[:, None] ** 2 + z * z)
        f.write((np.clip(1.2 - r, 0, 1) * 60000).astype("<u2").tobytes())
PY
done
median() { sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
cat "$DIR/v$N.raw" > /dev/null
cat_s=$( for r in $(seq "$ROUNDS"); do
  s=$(date +%s.%N); cat "$DIR/v$N.raw" > /dev/null; e=$(date +%s.%N)
  awk -v s="$s" -v e="$e" 'BEGIN {print e - s}'; done | median )
echo "cat of the ${N}^3 file, warm: ${cat_s} s (median of $ROUNDS)"
printf '%-40s %6s %10s %10s %12s %10s\n' binary size wall_s peak_MiB "(t-t64)/cat" "peak/bytes"
for b in "${BINS[@]}"; do
  declare -A wall=() rss=()
  for n in 64 "$N"; do
    runs=()
    for r in $(seq "$ROUNDS"); do
      /usr/bin/time -f '%e %M' -o "$DIR/time.txt" "$b" --volume "$DIR/v$n.raw" \
        --raw-dims "$n,$n,$n" --raw-type uint16 --size 64x64 -o "$DIR/out$n.png" --quiet
      runs+=("$(cat "$DIR/time.txt")")
    done
    wall[$n]=$(printf '%s\n' "${runs[@]}" | awk '{print $1}' | median)
    rss[$n]=$(printf '%s\n' "${runs[@]}" | awk '{print $2}' | median)
  done
  bytes=$((N * N * N * 2))
  ratio=$(awk -v a="${wall[$N]}" -v b="${wall[64]}" -v c="$cat_s" 'BEGIN {print (a - b) / c}')
  peak=$(awk -v r="${rss[$N]}" -v b="$bytes" 'BEGIN {print r * 1024 / b}')
  printf '%-40s %6s %10s %10d %12.1f %10.2f\n' "$b" "${N}^3" "${wall[$N]}" $((rss[$N] / 1024)) \
    "$ratio" "$peak"
  printf '%-40s %6s %10s %10d\n' "$b" "64^3" "${wall[64]}" $((rss[64] / 1024))
done
