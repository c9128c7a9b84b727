#pragma once
// The blocked voxel layout (RenderTuning::voxel_layout, VoxelLayout::Blocked;
// kernels/sampling.clh, CLR_VOXEL_BLOCK): the cells of a grid grouped in
// blocks of B^3, each block stored as the (B + 1)^3 voxels of its cells'
// corners, x fastest within a block and blocks in x, then y, then z order.
// A face between two blocks is stored in both; past the grid's last voxel
// along an axis the last is repeated (those copies are never sampled: the
// kernel clamps cells into the grid).
#include <clrender/volume.hpp>
#include <cstddef>
#include <glm/vec3.hpp>

namespace clrender::detail {

/// Cells per block edge that the renderer uses (a power of two): 33^3
/// voxels for 32^3 cells store 1.1 times the voxels.
constexpr int kVoxelBlock = 32;

/// Blocks along each axis of a grid of `dims` voxels (at least 2 per axis):
/// ceil((dims - 1) / block).
glm::ivec3 voxel_blocks(glm::ivec3 dims, int block);

/// Voxels the blocked layout stores for a grid of `dims` voxels.
std::size_t blocked_voxel_count(glm::ivec3 dims, int block);

/// The index in the blocked layout of the copy of voxel (x, y, z) that
/// block (bx, by, bz) stores (each coordinate in [b block, b block + block]).
std::size_t blocked_index(glm::ivec3 dims, int block, glm::ivec3 block_index, glm::ivec3 voxel);

/// Writes the voxels of `volume` (a whole volume, not a part) in the
/// blocked layout to `out`, blocked_voxel_count(dims, block) voxels of the
/// volume's sample type, on all hardware threads. Throws Error for a part.
void write_blocked_voxels(const Volume& volume, int block, std::byte* out);

}  // namespace clrender::detail
