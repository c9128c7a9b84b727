# Sourced by the locality benchmarks (bricks.sh, locality.sh): BIN (their
# first argument, default build/tools/clrender), ROUNDS (default 3), DIR
# ($LOADING_DIR, default /tmp/clrender_loading) and SIZES (default
# 256 512 1024), with the uint16 sphere ramps v$n.raw of every size in DIR
# (written once by loading.sh's generator).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
BIN=${1:-build/tools/clrender}
ROUNDS=${ROUNDS:-3}
DIR=${LOADING_DIR:-/tmp/clrender_loading}
SIZES=${SIZES:-256 512 1024}
for n in $SIZES; do
  [ -f "$DIR/v$n.raw" ] || N=$n ROUNDS=1 bash tools/bench/loading.sh "$BIN" > /dev/null
done
