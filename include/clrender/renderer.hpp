#pragma once
/// \file renderer.hpp
/// The OpenCL renderer and the double-precision CPU reference renderer.

#include <clrender/camera.hpp>
#include <clrender/device.hpp>
#include <clrender/image.hpp>
#include <clrender/settings.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <cstdint>
#include <glm/vec3.hpp>
#include <memory>
#include <vector>

namespace clrender {

/// What one render cost.
struct RenderStats {
  double kernel_ms = 0.0;      ///< ray-march kernel time from profiling events
  std::uint64_t samples = 0;   ///< volume samples taken by all rays
  double table_ms = 0.0;       ///< pre-integration kernels' time, when rebuilt
  bool table_rebuilt = false;  ///< whether this render rebuilt its table
  glm::ivec3 bricks{1, 1, 1};  ///< the brick grid it was marched in (RenderTuning::bricks)
  /// The layout of the voxels it read (RenderTuning::voxel_layout; bricks
  /// are always linear).
  VoxelLayout voxel_layout = VoxelLayout::Linear;
};

/// The state of a frame's rays between bricks, for the pixels [x0, x1) x
/// [y0, y1) of a `width`-wide image, row by row (sort-last rendering:
/// include/clrender/sort_last.hpp).
/// Per pixel kFloats floats, as the ray-march kernel carries them between
/// brick passes. The first kImageFloats are the image so far: colour and
/// opacity (premultiplied) at 0-3, then depth and value; the rest are the
/// march's own. fresh_ray_states() makes rays that have met nothing yet.
/// The layout is listed once, as CLR_RAY_STATE_FIELDS in
/// kernels/shared_types.h; these constants are its numbers for this header's
/// readers, and host/render/sort_last.cpp fails to compile if they differ.
struct RayStates {
  static constexpr std::size_t kFloats = 16;  ///< floats a pixel
  static constexpr std::size_t kDepth = 4;    ///< camera-space depth, +inf for none
  static constexpr std::size_t kValue = 5;    ///< the blend value, NaN for a miss
  static constexpr std::size_t kImageFloats = 6;  ///< the leading floats the image keeps
  int width = 0, x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::vector<float> data;
};

namespace detail {
struct RendererImpl;
}

/// Owns the device resources of a scene: programs, the uploaded volume and
/// the transfer-function tables. Uploads and table builds happen only when
/// their inputs change; a new camera costs one ray-march launch.
/// The Device must outlive the Renderer. Not thread-safe: one thread at a
/// time uses a Renderer (it may move between threads); for concurrent
/// renders give each thread its own Renderer, on one shared Device or on
/// one Device each (tests/render/test_concurrency.cpp).
class Renderer {
 public:
  /// One device; several render together through MultiDeviceRenderer
  /// (sort_last.hpp), a scene's through SceneSession (session.hpp).
  explicit Renderer(Device& device);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  void set_volume(const Volume& volume);
  void set_transfer_function(const TransferFunction& tf);
  /// The volume set, or nullptr; valid until the next set_volume (which
  /// replaces the volume's device copy whole).
  const Volume* volume() const;

  /// One image of the volume; `tuning` chooses how it is computed (code
  /// paths, lane width), not what it shows.
  Image render(const Camera& camera, const RenderSettings& settings,
               const RenderTuning& tuning = {});
  const RenderStats& last_stats() const;

  /// Sort-last rendering (include/clrender/sort_last.hpp), step one of a
  /// frame: sets up marching `bricks` (indices into the grid
  /// tuning.bricks, x fastest) for this camera and these settings (tables,
  /// kernel, uploads). The volume may be a part (Volume::part) that stores
  /// these bricks. Lasts until the next begin_march, render, set_volume or
  /// set_transfer_function.
  void begin_march(const Camera& camera, const RenderSettings& settings,
                   const RenderTuning& tuning, const std::vector<int>& bricks);
  /// Step two, once per piece: marches the rays of the pixels of `states`
  /// (a SortLastPlan piece: its corners on whole blocks of 8 x 8 lane
  /// tiles, 32 pixels, but at the image's far edges) through `bricks` (of
  /// those begun; empty: all of them) in visibility order, resuming from
  /// `states` and leaving their state there. A ray that meets them with
  /// its state as the bricks in front of them left it ends with the state
  /// one render() of the whole grid gives it. last_stats(): this call's
  /// passes and samples.
  void march(RayStates& states, const std::vector<int>& bricks = {});

 private:
  std::unique_ptr<detail::RendererImpl> impl_;
};

/// The CPU reference: the same mathematics in double precision, written
/// independently of the kernels; the oracle the tests trust. Reentrant.
Image render_reference(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                       const RenderSettings& settings);

}  // namespace clrender
