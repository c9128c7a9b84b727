#!/usr/bin/env bash
# Memory locality (issue 18): samples per second of 512x512 frames of raw
# uint16 volumes of 256^3, 512^3 and 1024^3 (tools/bench/loading.sh's
# sphere ramps, written into $LOADING_DIR), from three views (the default
# one, down the x axis, and oblique), in three variants:
#   linear-nopf  linear voxels, no prefetching (--prefetch-distance 0; the
#                default before prefetching)
#   linear       the defaults: linear voxels, prefetching 4 segments ahead
#                in volumes of 64 MiB or more (512^3 and 1024^3)
#   blocked      --voxel-layout blocked (blocks of 32^3 cells), prefetching
#                as the defaults do
# interleaved over ROUNDS rounds (default 3). Prints each median, its ratio
# to the 256^3 rate of the same variant and view, and its ratio to the
# 256^3 rate of the defaults (the issue's target: at least 0.9 at 512^3 and
# 1024^3).
#   bash tools/bench/locality.sh [BINARY]   (default build/tools/clrender)
# shellcheck source=tools/bench/volumes.sh
source "$(dirname "$0")/volumes.sh"
declare -A views=([default]="" [x-axis]="--azimuth 90" [oblique]="--azimuth 35 --elevation 25")
declare -A kinds=([linear-nopf]="--prefetch-distance 0" [linear]="" [blocked]="--voxel-layout blocked")
declare -A rates=()
for r in $(seq "$ROUNDS"); do
  for view in default x-axis oblique; do
    for kind in linear-nopf linear blocked; do
      for n in $SIZES; do
        # shellcheck disable=SC2086
        rate=$("$BIN" --volume "$DIR/v$n.raw" --raw-dims "$n,$n,$n" --raw-type uint16 \
          --size 512x512 ${views[$view]} ${kinds[$kind]} --frames 5 --quiet -o "$DIR/locality.png" |
          "${PYTHON:-/usr/bin/python3}" -c 'import json, sys; print(json.loads(sys.stdin.read())["msamples_per_s"])')
        rates[$view:$kind:$n]="${rates[$view:$kind:$n]:-} $rate"
      done
    done
  done
done
median() { tr ' ' '\n' | grep . | sort -g | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }
printf '%-8s %-12s %-7s %12s %9s %12s\n' view variant volume Msamples/s "vs 256^3" "vs default"
for view in default x-axis oblique; do
  default=$(echo "${rates[$view:linear:256]}" | median)
  for kind in linear-nopf linear blocked; do
    base=$(echo "${rates[$view:$kind:256]}" | median)
    for n in $SIZES; do
      m=$(echo "${rates[$view:$kind:$n]}" | median)
      printf '%-8s %-12s %-7s %12.1f %9.2f %12.2f\n' "$view" "$kind" "$n^3" "$m" \
        "$(awk -v a="$m" -v b="$base" 'BEGIN {print a / b}')" \
        "$(awk -v a="$m" -v b="$default" 'BEGIN {print a / b}')"
    done
  done
done
