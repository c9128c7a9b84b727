#pragma once
/// \file volume.hpp
/// Host-side scalar volumes and the built-in procedural fields.

#include <clrender/field.hpp>
#include <cstddef>
#include <cstdint>
#include <glm/vec3.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace clrender {

/// Storage type of the voxels, kept as is on the device.
enum class VoxelType { UInt8, Int16, UInt16, Float32 };

std::size_t voxel_size(VoxelType type);
const char* to_string(VoxelType type);

/// A read-only view of a volume's voxel bytes (what `std::vector` offered
/// callers of Volume::bytes: data(), size(), iteration).
class VoxelBytes {
 public:
  VoxelBytes(const std::byte* data, std::size_t size) : data_(data), size_(size) {}
  const std::byte* data() const { return data_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const std::byte* begin() const { return data_; }
  const std::byte* end() const { return data_ + size_; }
  std::byte operator[](std::size_t i) const { return data_[i]; }

 private:
  const std::byte* data_;
  std::size_t size_;
};

/// The value range of every block of a volume: block (bx, by, bz) holds the
/// voxels kBlock * (bx, by, bz) up to kBlock * (bx, by, bz) + kBlock on each
/// axis, both ends included (neighbouring blocks share their face voxels),
/// clamped to the volume; so its range bounds the trilinear interpolant
/// anywhere inside the block's box. Built with the volume's value range, in
/// the same parallel pass over the voxels; coarser grids (empty-space
/// skipping's macro-cells, bricks) are unions of whole blocks.
struct BlockRanges {
  static constexpr int kBlock = 8;
  glm::ivec3 dims{0};          ///< blocks per axis: ceil((voxels - 1) / kBlock)
  std::vector<float> lo, hi;  ///< per block, x fastest, data units
};

/// A box of voxels of a grid: lo .. lo + dims - 1 on each axis.
struct VoxelBox {
  glm::ivec3 lo{0}, dims{0};
};

/// A regular grid of scalar samples. Voxel (i, j, k) sits at
/// origin + (i*dx, j*dy, k*dz) in world space; x varies fastest in memory.
/// The volume's box runs from the first voxel centre to the last.
/// A Volume is valid once constructed (dims >= 2 on every axis, positive
/// finite spacing, data of the right size, finite values).
///
/// The voxels are immutable and shared: copies of a Volume (a Renderer's,
/// scaled()) share one block of voxels instead of copying it.
class Volume {
 public:
  Volume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
         std::vector<std::byte> data);

  /// Voxels the caller keeps (a numpy array, a mapped file), used in place:
  /// no copy is made. `data` points at `size` bytes that must not change
  /// while any copy of the Volume lives; the shared_ptr's owner (its
  /// deleter, or an aliasing shared_ptr's block) keeps them alive.
  /// Validated as the other constructor.
  Volume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
         std::shared_ptr<const std::byte> data, std::size_t size);

  /// Part of a volume, for sort-last rendering (each MPI rank holds its
  /// own): the whole grid is `dims` voxels placed by `spacing` and `origin`,
  /// of which `data` holds only those of `box` (x fastest, `size` bytes).
  /// The box must lie in the grid, span at least 2 voxels on each axis and
  /// be aligned to BlockRanges::kBlock (lo a multiple of it, and its last
  /// voxel a multiple of it or the grid's last), so that its blocks are
  /// whole blocks of the grid. value_min(), value_max() and block_ranges()
  /// then describe the stored voxels (blocks outside the box are empty:
  /// lo +inf, hi -inf) until with_ranges() gives the whole's.
  static Volume part(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
                     VoxelBox box, std::shared_ptr<const std::byte> data, std::size_t size);

  /// Throws InputError (naming the axis and the rule) unless `box` is one
  /// that part() accepts in a grid of `dims`: a reader checks a box so
  /// before it reads a byte.
  static void check_part_box(glm::ivec3 dims, VoxelBox box);

  /// The part of this (whole) volume in `box`, its voxels copied, as
  /// part() makes it (the box aligned as part() requires).
  Volume crop(VoxelBox box) const;

  /// The same voxels with the value range and block ranges of the whole
  /// volume (a part's, gathered from every part: the element-wise min of
  /// the parts' lo and max of their hi). `blocks` must have this volume's
  /// block grid.
  /// `field`: the procedural field the whole was sampled from, if any.
  Volume with_ranges(double value_min, double value_max, std::shared_ptr<const BlockRanges> blocks,
                     std::optional<ProceduralField> field = std::nullopt) const;

  /// Convenience: a float32 volume from values (x fastest).
  static Volume from_floats(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin,
                            const std::vector<float>& values);

  /// A procedural field sampled onto an n^3 grid spanning its domain. The
  /// field stays attached, so renderers may evaluate it analytically.
  static Volume from_field(const ProceduralField& field, int n);

  glm::ivec3 dims() const { return dims_; }
  glm::dvec3 spacing() const { return spacing_; }
  glm::dvec3 origin() const { return origin_; }
  VoxelType type() const { return type_; }
  /// The stored voxels: all of them, or a part's box (stored()).
  VoxelBytes bytes() const { return {data_.get(), size_}; }
  /// Voxels of the whole grid (a part stores fewer: stored()).
  std::size_t voxel_count() const;
  /// The voxels held: the whole grid, or a part's box.
  VoxelBox stored() const { return stored_; }
  bool is_part() const { return stored_.dims != dims_; }

  /// Smallest and largest voxel value.
  double value_min() const { return value_min_; }
  double value_max() const { return value_max_; }

  /// The value range of each block of kBlock^3 voxels (BlockRanges).
  const BlockRanges& block_ranges() const { return *blocks_; }

  /// Value of voxel (i, j, k) of the grid, as a double (a part: of its box).
  double voxel(int i, int j, int k) const;

  glm::dvec3 box_min() const { return origin_; }
  glm::dvec3 box_max() const;

  /// The procedural field this volume was sampled from, if any.
  const std::optional<ProceduralField>& field() const { return field_; }

  /// The same data made k times larger: spacing and origin multiplied by k.
  Volume scaled(double k) const;

 private:
  // The checks of the constructors; value_min_, value_max_ and blocks_, in
  // one pass over the voxels on every core.
  void validate_and_measure();
  void check_geometry() const;
  struct NoMeasure {};
  // Geometry only (Volume::part fills in its voxels).
  Volume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
         std::shared_ptr<const std::byte> data, std::size_t size, NoMeasure)
      : dims_(dims), spacing_(spacing), origin_(origin), type_(type), stored_{glm::ivec3(0), dims},
        data_(std::move(data)), size_(size) {
    check_geometry();
  }

  glm::ivec3 dims_;
  glm::dvec3 spacing_;
  glm::dvec3 origin_;
  VoxelType type_;
  VoxelBox stored_;  // {0, dims_} but for parts
  std::shared_ptr<const std::byte> data_;  // shared by copies, never changed
  std::size_t size_ = 0;
  double value_min_ = 0.0;
  double value_max_ = 0.0;
  std::shared_ptr<const BlockRanges> blocks_;  // shared by copies
  std::optional<ProceduralField> field_;
};

}  // namespace clrender
