#pragma once
// One pass over a volume's layers (of blocks, of slices) split over the
// cores: the value range and block ranges (volume.cpp) and the blocked
// voxel layout (render/voxel_layout.cpp).
#include <cstddef>
#include <functional>

namespace clrender::detail {

/// Threads for a pass over `layers` layers of a volume of `voxels`: one
/// below 2^21 voxels (starting threads would cost more than it saves),
/// else one per hardware thread, at most one per layer.
int layer_threads(int layers, std::size_t voxels);

/// Calls fn(t, z0, z1) for each t in [0, threads), on its own thread (the
/// last on the caller's), with the layers split evenly: [layers t /
/// threads, layers (t + 1) / threads). Returns when all have returned.
void for_layer_ranges(int layers, int threads, const std::function<void(int, int, int)>& fn);

}  // namespace clrender::detail
