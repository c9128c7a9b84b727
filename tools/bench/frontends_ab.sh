#!/usr/bin/env bash
# A/B of two builds' front ends in one run: the CLI's timed frames
# (`clrender --frames`) and the viewer's frames through its sockets
# (clrender_viewer_bench: drag, full, tf_edit), at 256^3 and 512^3, in
# interleaved rounds of alternating order; prints the medians of each side
# and the ratio B / A (a change to the host that must cost no speed: issue 26
# asks for 3 %).
#
#   bash tools/bench/frontends_ab.sh A_DIR B_DIR [ROUNDS] [SIZES]
#
# A_DIR / B_DIR hold clrender and clrender_viewer_bench (e.g. build/tools).
# ROUNDS default 5; SIZES default "256 512" (builtin:marschner-lobb:N).
set -euo pipefail
cd "$(dirname "$0")/../.."
A=$1
B=$2
ROUNDS=${3:-5}
SIZES=${4:-"256 512"}
OUT=$(mktemp -d)
side() {  # side DIR NAME ROUND N
  local dir=$1 name=$2 round=$3 n=$4
  "$dir/clrender" --volume "builtin:marschner-lobb:$n" --size 512x512 --frames 10 --quiet \
    > "$OUT/${name}_cli_${n}_$round.json"
  "$dir/clrender_viewer_bench" --volume "builtin:marschner-lobb:$n" --frames 10 \
    > "$OUT/${name}_viewer_${n}_$round.json"
}
for r in $(seq 1 "$ROUNDS"); do
  for n in $SIZES; do
    echo "frontends_ab: round $r of $ROUNDS, ${n}^3" >&2
    if (( r % 2 )); then
      side "$A" a "$r" "$n"
      side "$B" b "$r" "$n"
    else
      side "$B" b "$r" "$n"
      side "$A" a "$r" "$n"
    fi
  done
done
python3 - "$OUT" $SIZES <<'PY'
import glob, json, statistics, sys
out, sizes = sys.argv[1], sys.argv[2:]
def values(side, kind, n, path):
    got = []
    for f in sorted(glob.glob(f"{out}/{side}_{kind}_{n}_*.json")):
        j = json.loads(open(f).read())
        for key in path:
            j = j[key]
        got.append(j)
    return got
rows = [("cli", ["wall_ms_median"]), ("cli", ["render_ms_median"]),
        ("viewer", ["drag", "wall_ms_median"]), ("viewer", ["full", "wall_ms_median"]),
        ("viewer", ["tf_edit", "wall_ms_median"])]
print(f"{'what':32} {'A ms':>9} {'B ms':>9} {'B/A':>6}")
for n in sizes:
    for kind, path in rows:
        a = statistics.median(values("a", kind, n, path))
        b = statistics.median(values("b", kind, n, path))
        print(f"{kind + ' ' + '.'.join(path) + ' ' + n + '^3':32} {a:9.2f} {b:9.2f} {b / a:6.3f}")
PY
