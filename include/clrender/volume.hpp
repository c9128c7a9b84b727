#pragma once
/// \file volume.hpp
/// Host-side scalar volumes and the built-in procedural fields.

#include <clrender/field.hpp>
#include <cstddef>
#include <cstdint>
#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <vector>

namespace clrender {

/// Storage type of the voxels, kept as is on the device.
enum class VoxelType { UInt8, Int16, UInt16, Float32 };

std::size_t voxel_size(VoxelType type);
const char* to_string(VoxelType type);

/// A regular grid of scalar samples. Voxel (i, j, k) sits at
/// origin + (i*dx, j*dy, k*dz) in world space; x varies fastest in memory.
/// The volume's box runs from the first voxel centre to the last.
/// A Volume is valid once constructed (dims >= 2 on every axis, positive
/// finite spacing, data of the right size, finite values).
class Volume {
 public:
  Volume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
         std::vector<std::byte> data);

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
  const std::vector<std::byte>& bytes() const { return data_; }
  std::size_t voxel_count() const;

  /// Smallest and largest voxel value.
  double value_min() const { return value_min_; }
  double value_max() const { return value_max_; }

  /// Value of voxel (i, j, k), as a double.
  double voxel(int i, int j, int k) const;

  glm::dvec3 box_min() const { return origin_; }
  glm::dvec3 box_max() const;

  /// The procedural field this volume was sampled from, if any.
  const std::optional<ProceduralField>& field() const { return field_; }

  /// The same data made k times larger: spacing and origin multiplied by k.
  Volume scaled(double k) const;

 private:
  glm::ivec3 dims_;
  glm::dvec3 spacing_;
  glm::dvec3 origin_;
  VoxelType type_;
  std::vector<std::byte> data_;
  double value_min_ = 0.0;
  double value_max_ = 0.0;
  std::optional<ProceduralField> field_;
};

}  // namespace clrender
