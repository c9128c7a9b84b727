#pragma once
// The device copy of one volume (the renderer's first resource): the whole
// volume in its layout (linear in place or copied, or blocked), or its
// bricks (kept, or streamed one pass at a time), and what is per volume for
// empty-space skipping (the macro grid, the empty cells of a transfer
// function, the cells' value ranges). Renderer::set_volume replaces it
// whole, so nothing of one volume can serve the next: a new per-volume
// resource is a member here and nowhere else.
#include <clrender/volume.hpp>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <tuple>
#include <vector>

#include "cl/device_impl.hpp"
#include "render/bricks.hpp"
#include "render/cached.hpp"
#include "render/empty_space.hpp"
#include "render/frame_plan.hpp"

namespace clrender::detail {

/// The empty macro-cells: the transfer function, and the margins of both
/// tables' interpolation (skip_margin).
struct SkipKey {
  EffectiveTfKey tf;
  int table_size = 0, tf_table_size = 0;
  auto tie() const { return std::tuple_cat(tf.tie(), std::tie(table_size, tf_table_size)); }
};

class DeviceVolume {
 public:
  /// Builds the macro grid; the voxels reach the device at the first render
  /// that needs them, whole or in bricks (of at most 2^31 - 1 voxels each:
  /// the kernels index with 32 bits).
  DeviceVolume(DeviceImpl& dev, const Volume& volume);
  DeviceVolume(const DeviceVolume&) = delete;
  DeviceVolume& operator=(const DeviceVolume&) = delete;

  const Volume& volume() const { return volume_; }

  /// The whole volume on the device in the layout `voxel_block` (0:
  /// linear), uploaded when the layout changes.
  const cl::Buffer& whole(int voxel_block);

  /// Sets up the bricks of a bricked plan: kept with their buffers while
  /// the grid and ghost stay; streaming, none are kept.
  void use_bricks(const FramePlan& plan);
  const std::vector<Brick>& bricks() const { return bricks_; }
  /// Brick `index`'s buffer, uploaded at its first pass (not streaming).
  const cl::Buffer& brick_buffer(std::size_t index);
  /// A new device buffer of brick `b` (streaming: one per pass).
  cl::Buffer upload_brick(const Brick& b);

  /// Composite: the empty macro-cells' distances (empty_distances) for
  /// `key`, from the flags (1: empty) `classify(const MacroGrid&)` makes of
  /// the macro grid when the key changes.
  template <typename Classify>
  const cl::Buffer& skip_distances(const SkipKey& key, Classify&& classify) {
    if (!skip_.holds(key)) store_skip(key, classify(macro_));
    return skip_.buffer;
  }
  /// The fraction of the macro-cells the last skip_distances found empty.
  double empty_fraction() const { return empty_fraction_; }
  /// Blend max and min: each macro-cell's value range (lo, hi), for
  /// skipping cells that cannot change a ray's extreme.
  const cl::Buffer& cell_ranges();

 private:
  void store_skip(const SkipKey& key, const std::vector<std::uint8_t>& flags);

  DeviceImpl* dev_;
  Volume volume_;  // keeps the voxels alive that a CPU device reads in place
  cl::Buffer whole_;
  int whole_block_ = 0;                        // whole_'s layout (CLR_VOXEL_BLOCK)
  std::shared_ptr<std::byte> blocked_voxels_;  // on a CPU, what a blocked whole_ uses
  glm::ivec3 brick_grid_{0};
  int brick_ghost_ = 0;
  std::vector<Brick> bricks_;
  std::vector<cl::Buffer> brick_buffers_;
  MacroGrid macro_;
  Cached<SkipKey> skip_;
  double empty_fraction_ = 0.0;  // of the macro-cells, for `skip_`
  cl::Buffer cell_ranges_;
};

}  // namespace clrender::detail
