#!/usr/bin/env bash
# Sort-last over MPI ranks (docs/scaling.md): frame time, the longest
# march, the longest wait and the bytes sent, for 1-8 ranks at 512^2 and
# 1024^2, each with nothing to march (a transparent transfer function: the
# pipeline's own cost, what compositing costs here) and with the default
# transfer function; then each rank's peak memory for a large volume.
#   bash tools/bench/mpi_scaling.sh VOLUME.raw N [LARGE.raw M]   (uint16 N^3, M^3)
# Ranks beyond the cores share them (oversubscribed): read the waits as
# upper bounds there. Medians of 5 frames; one JSON line a run.
set -euo pipefail
CLI=${CLI:-build/tools/clrender}
VOL=$1 N=$2
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_hwloc_base_binding_policy=none
clear=$(mktemp --suffix=.json)
echo '{"colors": [[0, 1, 1, 1], [1, 1, 1, 1]], "attenuation": [[0, 0], [1, 0]]}' > "$clear"
run() {  # ranks, extra flags...
  local n=$1; shift
  if [ "$n" = 1 ]; then "$CLI" "$@"; else mpirun --oversubscribe -np "$n" "$CLI" "$@"; fi
}
for size in 512 1024; do
  for tf in clear default; do
    for n in 1 2 3 4 8; do
      flags=(--volume "$VOL" --raw-dims "$N,$N,$N" --raw-type uint16 --size "${size}x$size"
             --frames 5 -o /tmp/mpi_scaling.exr)
      [ "$tf" = clear ] && flags+=(--tf "$clear")
      echo "{\"size\": $size, \"tf\": \"$tf\", \"n\": $n, \"run\": $(run "$n" "${flags[@]}")}"
    done
  done
done
if [ $# -ge 4 ]; then
  for n in 1 2 4; do
    echo "{\"memory\": true, \"n\": $n, \"run\": $(run "$n" --volume "$3" --raw-dims "$4,$4,$4" \
      --raw-type uint16 --size 256x256 --frames 1 -o /tmp/mpi_scaling.exr)}"
  done
fi
rm -f "$clear"
