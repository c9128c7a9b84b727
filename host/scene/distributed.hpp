#pragma once
// A scene's volume over the ranks of a Cluster (include/clrender/cluster.hpp):
// each rank's part of it for a sort-last render, one brick a rank.
#include <clrender/cluster.hpp>
#include <clrender/io.hpp>
#include <clrender/scene.hpp>
#include <clrender/volume.hpp>
#include <glm/vec3.hpp>
#include <optional>

namespace clrender::detail {

struct DistributedVolume {
  Volume part;            ///< this rank's box, with the whole's value and block ranges
  glm::ivec3 grid{1};     ///< the bricks, one a rank (x fastest; brick k is rank k's)
  VolumeGrid whole;       ///< the whole volume's grid
  bool box_reads = true;  ///< each rank read its own box (else rank 0 sent them)
};

/// The brick grid of a sort-last render of a volume of `dims` over `ranks`:
/// the scene's `bricks` (which must then have `ranks` bricks), else
/// sort_last_grid.
glm::ivec3 distributed_grid(const Scene& scene, glm::ivec3 dims, int ranks);

/// This rank's part of the scene's volume (every rank calls it with the same
/// scene): read with offset reads of its own box where the format allows it
/// (volume_grid), else loaded whole by rank 0 and each box sent to its rank;
/// `given` (the same volume on every rank, e.g. an array every rank of a
/// Python script made) is cropped where it is. The value range and block
/// ranges are the whole's, reduced over the ranks. Throws the same error on
/// every rank when any rank fails (Cluster::agree).
DistributedVolume load_distributed_volume(const Scene& scene, Cluster& cluster,
                                          const std::optional<Volume>& given);

}  // namespace clrender::detail
