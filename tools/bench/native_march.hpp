#pragma once
// The native reference loop: the unshaded, post-classified scale-invariant
// ray march of kernels/raymarch.cl written as C++ (16-ray packets on GCC's
// vector extensions, -O3 -march=native, one thread per core), so the
// kernels' efficiency is a ratio measured on the same machine in the same
// run. Same rays, same segments, same 1D table.
#include <clrender/volume.hpp>
#include <cstdint>
#include <vector>

#include "shared_types.h"

namespace clrender::bench {

struct NativeResult {
  std::uint64_t samples = 0;
  std::vector<float> rgba;  // premultiplied, row-major
};

/// Marches every pixel of `params` through a uint16 `volume` with the
/// resampled transfer function `tf` (RenderParams::tf_size entries).
NativeResult native_march(const Volume& volume, const detail::RenderParams& params,
                          const std::vector<detail::Float4>& tf, int threads);

}  // namespace clrender::bench
