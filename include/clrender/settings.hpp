#pragma once
/// \file settings.hpp
/// Render settings: which integral, which classification, sampling.

#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <vector>

namespace clrender {

enum class Integral { ScaleInvariant, Standard };
enum class Classification { Post, Preintegrated };

/// Silhouette enhancement (docs/theory.md §7): off, exact alpha' = 1 - (1 - alpha)^g
/// (K 15), or approximate alpha' = min(1, alpha g) (K 16), g = |grad s| /
/// |grad s . u| clamped to kMaxSilhouetteFactor. Scale-invariant only.
enum class Silhouette { Off, Exact, Approx };

/// Local illumination (docs/theory.md §8): none, Phong (reflection only), Kraus'
/// model with diffuse and specular transmission (K 19), or with diffuse
/// transmission only (the paper's Figure 6(c)).
enum class Shading { None, Phong, Transmissive, TransmissiveDiffuse };

/// Largest silhouette factor g: grazing rays (|grad s . u| -> 0) are
/// clamped here, which bounds alpha' below 1 - (1 - alpha)^64.
constexpr double kMaxSilhouetteFactor = 64.0;

/// A directional light. `direction` points towards the light; in world
/// space, or in camera space (x right, y up, z towards the viewer) when
/// `camera_relative`.
struct Light {
  glm::dvec3 direction{0.0, 0.0, 1.0};
  glm::dvec3 rgb{1.0, 1.0, 1.0};
  double intensity = 1.0;
  bool camera_relative = true;
};

/// How a ray's samples become a pixel. Composite: the volume-rendering
/// integral (integral, classification, isosurfaces, shading). Max, Min: the
/// extreme of the reconstructed field along the ray inside the box
/// (maximum / minimum intensity projection); Average: its mean over the
/// ray's length inside the box. For these three the pixel is the transfer
/// function's colour at that value with opacity 1 - exp(-tau(value)), and
/// Image::value holds the value (docs/api.md, "Blend modes").
enum class Blend { Composite, Max, Min, Average };

/// A clipping plane: the half-space normal . x <= offset (world
/// coordinates) is kept. The normal need not be unit length.
struct ClipPlane {
  glm::dvec3 normal{0.0, 0.0, 1.0};
  double offset = 0.0;
};

/// A crop box: only world points with lo <= x <= hi (per axis) are kept.
struct CropBox {
  glm::dvec3 lo{0.0};
  glm::dvec3 hi{0.0};
};

/// At most this many clipping planes (the crop box adds its six faces).
constexpr int kMaxClipPlanes = 6;

/// How a volume that came from a procedural field is sampled: trilinear
/// interpolation of its grid, or the closed-form field in the kernel.
enum class FieldEvaluation { Grid, Analytic };

struct RenderSettings {
  int width = 512;
  int height = 512;
  Integral integral = Integral::ScaleInvariant;
  Blend blend = Blend::Composite;
  Classification classification = Classification::Preintegrated;
  FieldEvaluation field_evaluation = FieldEvaluation::Grid;
  /// Sampling distance in voxels of the smallest spacing.
  double step_voxels = 0.5;
  /// Early ray termination: a ray stops once its opacity reaches this.
  /// 1 disables it.
  double termination_opacity = 0.99;
  /// n of the n x n pre-integration tables (2 .. 4096).
  int table_size = 256;
  /// Slices of the standard 3D table over segment lengths 0 .. d (2 .. 256).
  int table_depth = 16;
  /// Standard integral: full width, as a fraction of the transfer-function
  /// domain, of the attenuation peak an isosurface becomes (see
  /// TransferFunction::with_isosurface_peaks).
  double iso_peak_width = 0.02;

  /// Clipping (docs/api.md, "Clipping"): each ray's interval inside the
  /// volume is cut exactly to these half-spaces and to the crop box.
  std::vector<ClipPlane> clip_planes;
  std::optional<CropBox> crop;
  /// Image::depth is the camera-space depth where a ray's accumulated
  /// opacity first reaches this, in (0, 1].
  double depth_threshold = 0.5;

  Silhouette silhouette = Silhouette::Off;
  Shading shading = Shading::None;
  /// Lights for shading; empty means one headlight (camera space +z).
  std::vector<Light> lights;
  double ambient = 0.2;
  glm::dvec3 specular{0.5, 0.5, 0.5};  ///< specular colour C_spec
  double shininess = 32.0;             ///< specular exponent p

  void validate() const;  ///< throws InputError naming the bad setting
};

/// How the device stores a voxel grid that it holds in one buffer
/// (RenderTuning::voxel_layout; bricks are always linear).
enum class VoxelLayout {
  /// The volume's own order, x fastest: on a CPU the device reads the
  /// volume's memory in place, with no copy.
  Linear,
  /// Blocks of 32^3 cells, each stored with its corners as 33^3 voxels
  /// (kernels/sampling.clh): a copy of 1.1 times the volume's bytes, made
  /// once, in which every cell's eight voxels lie close together. Large
  /// volumes march faster (docs/api.md, "Locality"); the image is the same
  /// bit for bit.
  Blocked,
};

/// Most bricks along one axis (RenderTuning::bricks).
constexpr int kMaxBricksPerAxis = 64;

/// How a render is carried out, apart from what it shows: switches and
/// resolutions for benchmarks and for tests that compare code paths
/// (Renderer::render's third argument). None changes a pixel beyond float
/// rounding, except tf_table_size, the resolution of the resampled
/// transfer function of post-classification.
struct RenderTuning {
  /// Skip macro-cells that cannot contribute (voxel grids only); off only
  /// for comparisons.
  bool empty_space_skipping = true;
  /// Rays each work-item marches together as vector lanes: 1, 4, 8 or 16;
  /// 0 chooses for the device (16 on CPUs, where it is how the kernels get
  /// SIMD; 1 elsewhere). Every value gives the same image up to rounding;
  /// with empty-space skipping, wider lanes may take a few more samples
  /// (the lanes look up macro-cells together).
  int rays_per_item = 0;
  /// Entries of the resampled 1D transfer-function table (post-classification).
  int tf_table_size = 4096;
  /// Standard pre-integration: look every segment up in the 3D table, not
  /// only the exit's partial one (to compare 3D against 2D lookups).
  bool standard_always_3d = false;
  /// Bricks per axis. (1, 1, 1): one brick, unless the volume exceeds one
  /// device allocation, when the renderer splits it as little as that
  /// needs. More: the volume is split into this grid of bricks, each with
  /// a ghost layer, marched one pass per brick in visibility order with
  /// the rays' state carried from pass to pass; every segment belongs to
  /// exactly one brick, so the image equals the unbricked one up to float
  /// rounding (docs/api.md, "Bricks"). At most (voxels - 1) per axis.
  glm::ivec3 bricks{1, 1, 1};
  /// The layout of the voxels on the device when the volume is one buffer
  /// (unbricked). Blocked falls back to linear where its copy would not
  /// fit one allocation or would hold 2^31 voxels or more.
  VoxelLayout voxel_layout = VoxelLayout::Linear;
  /// Segments ahead on each ray whose cell the kernel asks the cache to
  /// fetch (voxel grids; CPU devices, whose compiler has the builtin);
  /// 0 never; -1 chooses: 4 on CPUs for volumes of 64 MiB or more (smaller
  /// ones sit in the caches), else 0.
  int prefetch_distance = -1;

  void validate() const;  ///< throws InputError naming the bad setting
};

const char* to_string(Integral v);
const char* to_string(Classification v);
const char* to_string(FieldEvaluation v);
const char* to_string(Silhouette v);
const char* to_string(Shading v);
const char* to_string(Blend v);
const char* to_string(VoxelLayout v);
Blend parse_blend(const std::string& s);
VoxelLayout parse_voxel_layout(const std::string& s);
Silhouette parse_silhouette(const std::string& s);
Shading parse_shading(const std::string& s);
Integral parse_integral(const std::string& s);
Classification parse_classification(const std::string& s);
FieldEvaluation parse_field_evaluation(const std::string& s);

}  // namespace clrender
