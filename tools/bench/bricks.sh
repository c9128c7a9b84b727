#!/usr/bin/env bash
# Bricks and memory locality (issue 18): samples per second of 512x512
# frames of raw uint16 volumes of 256^3, 512^3 and 1024^3 (written by
# tools/bench/loading.sh's generator into $LOADING_DIR), unbricked and with
# bricks of about 256^3 each, and unbricked at the image size that keeps
# neighbouring rays half a voxel apart as 256^3 at 512^2 does (512^3 at
# 1024^2, 1024^3 at 2048^2: the rate then shows what the volume's size alone
# costs, apart from rays too far apart to share cache lines), interleaved
# over ROUNDS rounds (default 3); prints each variant's median and its
# ratio to the 256^3 unbricked rate.
#   bash tools/bench/bricks.sh [BINARY]   (default build/tools/clrender)
# shellcheck source=tools/bench/volumes.sh
source "$(dirname "$0")/volumes.sh"
declare -A rates=()
variants=()
for n in $SIZES; do
  variants+=("$n:1,1,1:512")
  k=$((n / 256))
  [ "$k" -ge 2 ] && variants+=("$n:$k,$k,$k:512" "$n:1,1,1:$((2 * n))")
done
for r in $(seq "$ROUNDS"); do
  for v in "${variants[@]}"; do
    IFS=: read -r n b px <<< "$v"
    rate=$("$BIN" --volume "$DIR/v$n.raw" --raw-dims "$n,$n,$n" --raw-type uint16 --size "${px}x$px" \
      --bricks "$b" --frames 5 --quiet -o "$DIR/bricks.png" |
      python3 -c 'import json, sys; print(json.loads(sys.stdin.read())["msamples_per_s"])')
    rates[$v]="${rates[$v]:-} $rate"
  done
done
median() { tr ' ' '\n' | grep . | sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
base=$(echo "${rates[256:1,1,1:512]}" | median)
printf '%-8s %-8s %-6s %12s %8s\n' volume bricks image Msamples/s "vs 256^3"
for v in "${variants[@]}"; do
  IFS=: read -r n b px <<< "$v"
  m=$(echo "${rates[$v]}" | median)
  printf '%-8s %-8s %-6s %12.1f %8.2f\n' "$n^3" "$b" "$px^2" "$m" "$(awk -v a="$m" -v b="$base" 'BEGIN {print a / b}')"
done
