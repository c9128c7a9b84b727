#!/usr/bin/env bash
# Installs clrender's build and test dependencies from Debian 12's packages.
# Idempotent: only packages not yet installed are fetched. GDCM
# (libgdcm-dev) reads DICOM; python3-pydicom only ships real DICOM files for
# tests/unit/test_dicom.cpp (its tests skip without it). MetaImage needs no
# package (clrender's own parser; ITK's libinsighttoolkit5-dev, which
# brought GDCM, DCMTK, HDF5 and MINC, is no longer needed). NIfTI-1 and
# NIfTI-2 are read through niftilib's nifti2_io: libnifti2-dev has nifti2.h
# and libnifti2.so; nifti2_io.h itself comes with libniftiio-dev, which
# libnifti2-dev depends on (so it is not named; its libniftiio.so, the
# NIfTI-1-only library with the same symbol names, is not linked).
# The viewer (`clrender serve`) uses header-only Boost.Beast and Asio
# (libboost-dev); its browser test drives Debian's chromium through
# chromium-driver and python3-selenium (it skips without them).
# `mpirun -np N clrender` (sort-last over MPI ranks, docs/scaling.md) and
# its tests (tests/mpi) use OpenMPI: libopenmpi-dev and openmpi-bin.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  pocl-opencl-icd ocl-icd-opencl-dev opencl-clhpp-headers opencl-c-headers clinfo
  libglm-dev libopenimageio-dev openimageio-tools fonts-dejavu-core
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev
  libteem-dev zlib1g-dev
  libnifti2-dev libgdcm-dev
  python3-pydicom
  clang-14 libclang-rt-14-dev
  python3-dev pybind11-dev python3-numpy python3-pytest python3-openimageio
  libboost-dev chromium chromium-driver python3-selenium
  libopenmpi-dev openmpi-bin
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
