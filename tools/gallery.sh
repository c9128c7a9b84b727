#!/usr/bin/env bash
# Renders the paper's figures from the scene files in tools/gallery/scenes
# (fig*.json), and a row of blend modes and clipping on a real scan
# (row*.json, when tools/fetch_sample_data.sh has fetched it), into a
# folder, with a labelled contact sheet of all of them.
#   bash tools/gallery.sh [OUT_DIR] [--update-readme]
# --update-readme also writes the small contact sheet shown in README.md.
# Then it measures the figures' claims (build/tools/clrender_claims, at
# CLAIMS_SIZE x CLAIMS_SIZE, 256 by default) and prints them, keeping them
# in OUT_DIR/claims.txt and OUT_DIR/claims.json.
# Needs a build (see README) and oiiotool (openimageio-tools).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-gallery}
CLI=${CLRENDER_CLI:-build/tools/clrender}
CLAIMS=${CLRENDER_CLAIMS:-build/tools/clrender_claims}
FONT=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
for tool in "$CLI" "$CLAIMS"; do
  [ -x "$tool" ] || { echo "gallery: $tool not found; build first (see README)" >&2; exit 1; }
done
mkdir -p "$OUT"
# tile SCENE TEXT_COLOUR: renders a scene to OUT/NAME.png and prints the
# path of its labelled 256x256 tile.
tile() {
  local scene=$1 color=$2 name title
  name=$(basename "$scene" .json)
  title=$(sed -n 's/.*"title": "\(.*\)".*/\1/p' "$scene")
  echo "gallery: $name" >&2
  "$CLI" --scene "$scene" -o "$OUT/$name.png" >&2
  oiiotool "$OUT/$name.png" --resize 256x256 --ch R,G,B \
    --text:x=8:y=248:size=15:color="$color":font="$FONT" "$title" -o "$OUT/.tile_$name.png" >&2
  echo "$OUT/.tile_$name.png"
}
tiles=()
for scene in tools/gallery/scenes/fig*.json; do
  tiles+=("$(tile "$scene" 0,0,0)")
done
while (( ${#tiles[@]} % 4 )); do  # white tiles complete the last row
  blank="$OUT/.tile_blank_${#tiles[@]}.png"
  oiiotool --create 256x256 3 --fill:color=1,1,1 256x256 -o "$blank"
  tiles+=("$blank")
done
# A last row beyond the paper: blend modes, clipping and a crop box on a real
# scan (tools/fetch_sample_data.sh; the row is left out when it is absent).
row=()
if [ -s data/ch2.nii.gz ]; then
  for scene in tools/gallery/scenes/row*.json; do
    row+=("$(tile "$scene" 1,1,1)")
  done
  tiles+=("${row[@]}")
else
  echo "gallery: data/ch2.nii.gz absent (bash tools/fetch_sample_data.sh): no blend/clipping row"
fi
oiiotool "${tiles[@]}" --mosaic:pad=4 4x$(( (${#tiles[@]} + 3) / 4 )) -o "$OUT/contact_sheet.png"
rm -f "${tiles[@]}"
echo "gallery: $OUT/contact_sheet.png"
if [ "${2:-}" = "--update-readme" ]; then
  oiiotool "$OUT/contact_sheet.png" --resize 50% -o docs/images/gallery.png
  echo "gallery: docs/images/gallery.png"
  if [ ${#row[@]} -gt 0 ]; then
    oiiotool "${row[@]}" --mosaic:pad=4 ${#row[@]}x1 -o docs/images/blend_clip_row.png
    echo "gallery: docs/images/blend_clip_row.png"
  fi
  # README "What scale invariance buys": the same scene and transfer function
  # (the CLI's default for builtin:coulomb) on data 10 times smaller and 10
  # times larger, under both integrals.
  pair=()
  for integral in scale-invariant standard; do
    for k in 0.1 10; do
      tile="$OUT/.scale_${integral}_$k.png"
      "$CLI" --volume builtin:coulomb --integral "$integral" --spacing-scale "$k" --size 240x240 \
        --background 1,1,1 -o "$tile"
      oiiotool "$tile" --ch R,G,B --text:x=8:y=232:size=14:color=0,0,0:font="$FONT" \
        "$integral, k = $k" -o "$tile"
      pair+=("$tile")
    done
  done
  oiiotool "${pair[@]}" --mosaic:pad=4 2x2 -o docs/images/scale_invariance.png
  rm -f "${pair[@]}"
  echo "gallery: docs/images/scale_invariance.png"
fi
"$CLAIMS" --size "${CLAIMS_SIZE:-256}" --json "$OUT/claims.json" | tee "$OUT/claims.txt"
echo "gallery: $OUT/claims.txt, $OUT/claims.json"
