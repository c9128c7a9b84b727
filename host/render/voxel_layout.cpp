#include "render/voxel_layout.hpp"

#include <algorithm>
#include <clrender/error.hpp>
#include <cstring>

#include "core/parallel_layers.hpp"

namespace clrender::detail {

glm::ivec3 voxel_blocks(glm::ivec3 dims, int block) { return (dims + (block - 2)) / block; }

std::size_t blocked_voxel_count(glm::ivec3 dims, int block) {
  const glm::ivec3 nb = voxel_blocks(dims, block);
  const std::size_t side = std::size_t(block) + 1;
  return std::size_t(nb.x) * std::size_t(nb.y) * std::size_t(nb.z) * side * side * side;
}

std::size_t blocked_index(glm::ivec3 dims, int block, glm::ivec3 b, glm::ivec3 v) {
  const glm::ivec3 nb = voxel_blocks(dims, block);
  const std::size_t side = std::size_t(block) + 1;
  const glm::ivec3 l = v - b * block;
  const std::size_t first =
      ((std::size_t(b.z) * nb.y + std::size_t(b.y)) * nb.x + std::size_t(b.x)) * side * side * side;
  return first + (std::size_t(l.z) * side + std::size_t(l.y)) * side + std::size_t(l.x);
}

namespace {

// The block layers [z0, z1) of the layout: for each voxel row of a block
// layer, each block along x gets its B + 1 voxels of the row.
void write_layers(const std::byte* in, glm::ivec3 n, std::size_t es, int block, int z0, int z1,
                  std::byte* out) {
  const glm::ivec3 nb = voxel_blocks(n, block);
  const int side = block + 1;
  const std::size_t block_bytes = std::size_t(side) * side * side * es;
  for (int bz = z0; bz < z1; ++bz) {
    for (int by = 0; by < nb.y; ++by) {
      std::byte* first = out + blocked_index(n, block, {0, by, bz}, {0, by * block, bz * block}) * es;
      for (int z = 0; z < side; ++z) {
        const int gz = std::min(n.z - 1, bz * block + z);
        for (int y = 0; y < side; ++y) {
          const int gy = std::min(n.y - 1, by * block + y);
          const std::byte* row = in + (std::size_t(gz) * n.y + std::size_t(gy)) * n.x * es;
          std::byte* dst = first + (std::size_t(z) * side + std::size_t(y)) * side * es;
          for (int bx = 0; bx < nb.x; ++bx, dst += block_bytes) {
            const int x0 = bx * block, have = std::min(side, n.x - x0);
            std::memcpy(dst, row + std::size_t(x0) * es, std::size_t(have) * es);
            for (int x = have; x < side; ++x) {
              std::memcpy(dst + std::size_t(x) * es, row + std::size_t(n.x - 1) * es, es);
            }
          }
        }
      }
    }
  }
}

}  // namespace

void write_blocked_voxels(const Volume& volume, int block, std::byte* out) {
  if (volume.is_part()) throw Error("write_blocked_voxels: the volume is a part of one");
  const glm::ivec3 n = volume.dims();
  const std::size_t es = voxel_size(volume.type());
  const int layers = voxel_blocks(n, block).z;
  const std::byte* in = volume.bytes().data();
  for_layer_ranges(layers, layer_threads(layers, volume.voxel_count()),
                   [&](int, int z0, int z1) { write_layers(in, n, es, block, z0, z1, out); });
}

}  // namespace clrender::detail
