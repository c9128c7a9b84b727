#!/usr/bin/env bash
# Before/after image comparison for refactors: renders every gallery scene and
# every combination of integral, classification, shading, silhouettes, field
# storage (grid, analytic; uint8, int16, uint16, float32 voxels), projection,
# lane width and empty-space skipping with two clrender binaries, to EXR
# (float pixels), and compares each pair.
#
#   bash tools/image_regression.sh render CLRENDER_BINARY OUT_DIR [SIZE]
#   bash tools/image_regression.sh compare DIR_A DIR_B [TOLERANCE]
#   bash tools/image_regression.sh ab OLD_BINARY NEW_BINARY [TOLERANCE] [SIZE]
#
# `ab` renders with both into a temporary folder and compares. The tolerance
# is the largest allowed difference of any channel of any pixel (default
# 2e-4, issue 13's bound). Prints one line per image that differs more, and
# a summary line `N passed, N failed`; exits 1 when any failed.
# Needs idiff (openimageio-tools). Uses the CPU device unless CLRENDER_DEVICE
# says otherwise; keep both runs on the same device.
set -euo pipefail
cd "$(dirname "$0")/.."

render() {
  local cli=$1 out=$2 size=${3:-96x96}
  mkdir -p "$out"
  local n=0
  for scene in tools/gallery/scenes/fig*.json; do
    "$cli" --scene "$scene" --size "$size" --quiet -o "$out/gallery_$(basename "$scene" .json).exr"
    n=$((n + 1))
  done
  # The whole mode matrix on the Coulomb field (continuous transfer function
  # and two isosurfaces) at 48^3.
  local iso=(--iso "2.4:0.35:#264dff" --iso "5:0.55:#ff2600" --tf tools/gallery/scenes/grid_tf.json)
  for integral in scale-invariant standard; do
    for cls in preintegrated post; do
      for shading in none phong transmissive transmissive-diffuse; do
        for sil in off exact approx; do
          [ "$integral" = standard ] && [ "$sil" != off ] && continue
          for field in grid analytic; do
            for proj in perspective orthographic; do
              local name="m_${integral}_${cls}_${shading}_${sil}_${field}_${proj}"
              "$cli" --volume builtin:coulomb:48 "${iso[@]}" --integral "$integral" \
                --classification "$cls" --shading "$shading" --silhouette "$sil" \
                --field "$field" --projection "$proj" --azimuth 25 --elevation 15 \
                --size "$size" --quiet -o "$out/$name.exr"
              n=$((n + 1))
            done
          done
        done
      done
    done
  done
  # Lane widths and empty-space skipping (on a volume with empty space), the
  # standard integral's partial exit step, a volume seen from inside.
  for integral in scale-invariant standard; do
    for cls in preintegrated post; do
      for lanes in 1 4 8 16; do
        for skip in on off; do
          local flags=()
          [ "$skip" = off ] && flags+=(--no-empty-space-skipping)
          "$cli" --volume builtin:hydrogen:64 --iso "0.05:0.5:#ff8800" --integral "$integral" \
            --classification "$cls" --rays-per-item "$lanes" "${flags[@]}" --spacing-scale 0.05 \
            --azimuth 40 --elevation 30 --size "$size" --quiet \
            -o "$out/l_${integral}_${cls}_${lanes}_${skip}.exr"
          n=$((n + 1))
        done
      done
      "$cli" --volume builtin:marschner-lobb:40 --iso "0.5:0.6:#ffffff" --integral "$integral" \
        --classification "$cls" --step 0.7 --zoom 3 --size "$size" --quiet \
        -o "$out/z_${integral}_${cls}_zoom.exr"
      "$cli" --volume builtin:sphere:32 --integral "$integral" --classification "$cls" \
        --eye 15.5,15.5,15.5 --look-at 31,31,31 --size "$size" --quiet \
        -o "$out/z_${integral}_${cls}_inside.exr"
      n=$((n + 2))
    done
  done
  # Voxel storage: the same field as uint8, int16, uint16 and float32 raw
  # volumes (kept as stored on the device).
  local raw="$out/.raw"
  mkdir -p "$raw"
  python3 - "$raw" <<'PY'
import array, math, sys
n = 40
for name, code, lo, hi in (("uint8", "B", 0, 255), ("int16", "h", -30000, 30000),
                           ("uint16", "H", 0, 65535), ("float32", "f", -1.5, 2.5)):
    a = array.array(code)
    for k in range(n):
        for j in range(n):
            for i in range(n):
                x, y, z = (2.0 * c / (n - 1) - 1.0 for c in (i, j, k))
                v = 0.5 + 0.5 * math.cos(3.0 * math.sqrt(x * x + y * y + 0.5 * z * z))
                q = lo + v * (hi - lo)
                a.append(q if code == "f" else int(round(q)))
    if sys.byteorder != "little":
        a.byteswap()
    with open(f"{sys.argv[1]}/{name}.raw", "wb") as f:
        a.tofile(f)
PY
  for type in uint8 int16 uint16 float32; do
    for cls in preintegrated post; do
      "$cli" --volume "$raw/$type.raw" --raw-dims 40,40,40 --raw-type "$type" \
        --classification "$cls" --shading phong --azimuth 20 --elevation 10 --size "$size" \
        --quiet -o "$out/v_${type}_${cls}.exr"
      n=$((n + 1))
    done
  done
  rm -rf "$raw"
  echo "image_regression: $n images in $out"
}

# The channel names of an image, comma-separated.
channels() {
  oiiotool --info -v "$1" | sed -n 's/^ *channel list: *//p' | tr -d ' '
}

compare() {
  local a=$1 b=$2 tol=${3:-2e-4}
  local passed=0 failed=0 worst=0 worst_name=""
  local scratch
  scratch=$(mktemp -d)
  trap 'rm -rf "$scratch"' RETURN
  for fa in "$a"/*.exr; do
    local name fb line err
    name=$(basename "$fa")
    fb="$b/$name"
    if [ ! -f "$fb" ]; then
      echo "image_regression: $name: missing in $b"
      failed=$((failed + 1))
      continue
    fi
    # Images that gained channels (e.g. the depth channel Z) are compared
    # on the channels the older one has.
    local ca cb
    ca=$(channels "$fa")
    cb=$(channels "$fb")
    if [ "$ca" != "$cb" ]; then
      oiiotool "$fb" --ch "$ca" -o "$scratch/$name"
      fb="$scratch/$name"
    fi
    line=$(idiff -abs -fail "$tol" -warn "$tol" "$fa" "$fb" 2>&1 || true)
    err=$(sed -n 's/.*Max error *= *\([-+0-9.eE]*\).*/\1/p' <<<"$line" | head -1)
    if [ -z "$err" ]; then
      # Identical images print no error statistics.
      if grep -q "PASS" <<<"$line"; then err=0; else err=inf; fi
    fi
    if awk -v e="$err" -v t="$tol" 'BEGIN { exit !(e == "inf" || e > t) }'; then
      echo "image_regression: $name: max difference $err > $tol"
      failed=$((failed + 1))
    else
      passed=$((passed + 1))
    fi
    if awk -v e="$err" -v w="$worst" 'BEGIN { exit !(e != "inf" && e > w) }'; then
      worst=$err
      worst_name=$name
    fi
  done
  echo "image_regression: largest difference $worst (${worst_name:-none}), tolerance $tol"
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
}

case "${1:-}" in
  render) render "$2" "$3" "${4:-96x96}" ;;
  compare) compare "$2" "$3" "${4:-2e-4}" ;;
  ab)
    tmp=$(mktemp -d)
    trap 'rm -rf "$tmp"' EXIT
    render "$2" "$tmp/a" "${5:-96x96}"
    render "$3" "$tmp/b" "${5:-96x96}"
    compare "$tmp/a" "$tmp/b" "${4:-2e-4}"
    ;;
  *)
    sed -n '2,17p' "$0" >&2
    exit 2
    ;;
esac
