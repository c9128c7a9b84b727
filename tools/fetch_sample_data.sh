#!/usr/bin/env bash
# Fetches real sample volumes from Debian's archive into a folder (default:
# data/ in the repository, git-ignored). Packages are downloaded with
# `apt-get download` and unpacked with `dpkg-deb -x`; nothing is installed and
# no root is needed. Idempotent: files already present are kept.
#
#   bash tools/fetch_sample_data.sh [DIR]
#
# Gives:
#   ch2.nii.gz                     Colin27 T1 brain (mricron-data)
#   KmeansTest_T1UCharRaw.nii.gz   MRI head, uint8 (insighttoolkit5-examples)
#   MRI.data                       OpenDX MRI head, raw big-endian uint16 (dxsamples);
#                                  128x128x16 with the 16-axis fastest, so read it as
#                                  --raw-dims 16,128,128 --raw-type uint16 --raw-endian big
#                                  --raw-spacing 2.066667,1.773153,1.773153
#   mri.general                    OpenDX's header for MRI.data (grid, type, positions),
#                                  where the layout above comes from
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="${1:-$here/data}"
mkdir -p "$dest"
dest="$(cd "$dest" && pwd)"

# package, path inside the package (a glob), file name in $dest
items=(
  "mricron-data|*/ch2.nii.gz|ch2.nii.gz"
  "insighttoolkit5-examples|*/KmeansTest_T1UCharRaw.nii.gz|KmeansTest_T1UCharRaw.nii.gz"
  "dxsamples|*/MRI.data|MRI.data"
  "dxsamples|*/mri.general|mri.general"
)

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

for item in "${items[@]}"; do
  IFS='|' read -r package pattern name <<<"$item"
  if [ -s "$dest/$name" ]; then
    echo "fetch_sample_data: $name present"
    continue
  fi
  echo "fetch_sample_data: $name from $package"
  if [ ! -d "$work/$package/root" ]; then
    mkdir -p "$work/$package"
    (cd "$work/$package" && apt-get download -q "$package" >/dev/null)
    dpkg-deb -x "$work/$package"/*.deb "$work/$package/root"
  fi
  # Some packages ship the file compressed once more (e.g. MRI.data.gz).
  found="$(find "$work/$package/root" -path "$pattern" -print -quit)"
  if [ -z "$found" ]; then
    found="$(find "$work/$package/root" -path "$pattern.gz" -print -quit)"
    if [ -z "$found" ]; then
      echo "fetch_sample_data: $name not found in $package" >&2
      exit 1
    fi
    gzip -dc "$found" >"$dest/$name.part"
  else
    cp "$found" "$dest/$name.part"
  fi
  mv "$dest/$name.part" "$dest/$name"
done
echo "fetch_sample_data: done, files in $dest"
