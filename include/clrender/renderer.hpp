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

namespace clrender {

/// What one render cost.
struct RenderStats {
  double kernel_ms = 0.0;      ///< ray-march kernel time from profiling events
  std::uint64_t samples = 0;   ///< volume samples taken by all rays
  double table_ms = 0.0;       ///< pre-integration kernels' time, when rebuilt
  bool table_rebuilt = false;  ///< whether this render rebuilt its table
  glm::ivec3 bricks{1, 1, 1};  ///< the brick grid it was marched in (RenderTuning::bricks)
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
  explicit Renderer(Device& device);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  void set_volume(const Volume& volume);
  void set_transfer_function(const TransferFunction& tf);

  /// One image of the volume; `tuning` chooses how it is computed (code
  /// paths, lane width), not what it shows.
  Image render(const Camera& camera, const RenderSettings& settings,
               const RenderTuning& tuning = {});
  const RenderStats& last_stats() const;

 private:
  std::unique_ptr<detail::RendererImpl> impl_;
};

/// The CPU reference: the same mathematics in double precision, written
/// independently of the kernels; the oracle the tests trust. Reentrant.
Image render_reference(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                       const RenderSettings& settings);

}  // namespace clrender
