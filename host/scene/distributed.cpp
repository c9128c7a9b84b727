// A scene's volume over the ranks of a Cluster (distributed.hpp).
#include "scene/distributed.hpp"

#include <clrender/error.hpp>
#include <clrender/sort_last.hpp>
#include <memory>
#include <string>
#include <vector>

namespace clrender::detail {

glm::ivec3 distributed_grid(const Scene& scene, glm::ivec3 dims, int ranks) {
  const glm::ivec3 asked = scene.tuning.bricks;
  if (asked == glm::ivec3(1)) return sort_last_grid(dims, ranks);
  const long long n = (long long)asked.x * asked.y * asked.z;
  if (n != ranks) {
    throw InputError("bricks: " + std::to_string(asked.x) + "," + std::to_string(asked.y) + "," +
                     std::to_string(asked.z) + " is " + std::to_string(n) + " bricks for " +
                     std::to_string(ranks) + " ranks (with mpirun, one brick a rank)");
  }
  return asked;
}

DistributedVolume load_distributed_volume(const Scene& scene, Cluster& cluster,
                                          const std::optional<Volume>& given) {
  const int rank = cluster.rank(), size = cluster.size();
  if (scene.settings.field_evaluation != FieldEvaluation::Grid) {
    throw InputError("field-evaluation: with mpirun, only 'grid' (each rank holds voxels)");
  }
  // The grid: from the header alone where the format allows box reads;
  // else rank 0 loads the whole (a given volume is whole everywhere).
  std::optional<VolumeGrid> header;
  std::optional<Volume> whole;
  cluster.agree([&] {
    if (given) {
      const double k = scene.volume.spacing_scale;
      whole = k == 1.0 ? *given : given->scaled(k);
    } else {
      header = volume_grid(scene);
      if (!header && rank == 0) whole = load_volume(scene);
    }
    if (whole) header = VolumeGrid{whole->dims(), whole->spacing(), whole->origin(), whole->type()};
  });
  // Rank 0's grid for everyone: whether it was read from a header or a
  // whole volume, and whether the whole was a built-in field (its default
  // transfer function depends on it).
  double geometry[12] = {};
  if (rank == 0) {
    for (int a = 0; a < 3; ++a) {
      geometry[a] = header->dims[a];
      geometry[3 + a] = header->spacing[a];
      geometry[6 + a] = header->origin[a];
    }
    geometry[9] = double(int(header->type));
    geometry[10] = whole && !given ? 1.0 : 0.0;  // scatter from rank 0
    geometry[11] = whole && whole->field() ? double(int(whole->field()->kind)) : -1.0;
  }
  cluster.broadcast(geometry, sizeof geometry, 0);
  const bool box_reads = geometry[10] == 0.0;
  glm::ivec3 grid(1);
  VolumeGrid g;
  g.dims = {int(geometry[0]), int(geometry[1]), int(geometry[2])};
  g.spacing = {geometry[3], geometry[4], geometry[5]};
  g.origin = {geometry[6], geometry[7], geometry[8]};
  g.type = VoxelType(int(geometry[9]));
  const int field = int(geometry[11]);
  VoxelBox box;
  cluster.agree([&] {
    grid = distributed_grid(scene, g.dims, size);
    box = sort_last_box(g.dims, g.spacing, scene.settings, grid, rank);
  });

  // This rank's voxels: its own offset reads, its crop of a given volume,
  // or its box from rank 0.
  std::optional<Volume> part;
  if (box_reads) {
    cluster.agree([&] { part = whole ? whole->crop(box) : load_volume_part(scene, box); });
  } else {
    std::vector<std::byte> received;
    if (rank == 0) {
      for (int r = 1; r < size; ++r) {
        const Volume theirs =
            whole->crop(sort_last_box(g.dims, g.spacing, scene.settings, grid, r));
        cluster.send_bytes(theirs.bytes().data(), theirs.bytes().size(), r);
      }
    } else {
      received.resize(std::size_t(box.dims.x) * box.dims.y * box.dims.z * voxel_size(g.type));
      cluster.receive_bytes(received.data(), received.size(), 0);
    }
    cluster.agree([&] {
      if (rank == 0) {
        part = whole->crop(box);
        return;
      }
      auto block = std::make_shared<const std::vector<std::byte>>(std::move(received));
      part = Volume::part(g.dims, g.spacing, g.origin, g.type, box,
                          std::shared_ptr<const std::byte>(block, block->data()), block->size());
    });
  }
  whole.reset();

  // The whole's value range and block ranges, from every part's.
  const BlockRanges& mine = part->block_ranges();
  std::vector<double> lo(mine.lo.begin(), mine.lo.end()), hi(mine.hi.begin(), mine.hi.end());
  cluster.all_reduce(lo, Reduction::Min);
  cluster.all_reduce(hi, Reduction::Max);
  std::vector<double> range = {part->value_min(), part->value_max()};
  std::vector<double> range_hi = {range[1]};
  range.resize(1);
  cluster.all_reduce(range, Reduction::Min);
  cluster.all_reduce(range_hi, Reduction::Max);
  auto blocks = std::make_shared<BlockRanges>();
  blocks->dims = mine.dims;
  blocks->lo.assign(lo.begin(), lo.end());
  blocks->hi.assign(hi.begin(), hi.end());
  return {part->with_ranges(
              range[0], range_hi[0], blocks,
              field < 0 ? std::nullopt : std::optional(ProceduralField{FieldKind(field)})),
          grid, g, box_reads};
}

}  // namespace clrender::detail
