#pragma once
/// \file sort_last.hpp
/// Sort-last rendering: a volume's bricks spread over several renderers
/// (devices in one process, MultiDeviceRenderer; or MPI ranks, a
/// SceneSession over a Cluster: cluster.hpp, mpi.hpp),
/// with the image composited exactly in visibility order.
///
/// Every ray marches the bricks it meets front to back, as one renderer
/// does with RenderTuning::bricks, and where the next brick is another
/// renderer's, its state (RayStates: colour and opacity, the depth
/// crossing, the blend value, the sample count) travels there. So the image
/// is the one-renderer image: early ray termination and the opacity
/// threshold of depth included, which compositing partial images (binary
/// swap, radix-k) cannot give, because a brick's part of a ray depends on
/// the opacity in front of it. Parallelism comes from a pipeline: the image
/// is cut into pieces of kPieceRows x kPieceColumns pixels, each passed
/// from brick to brick on its own, so renderers work on different pieces
/// at once (docs/scaling.md).

#include <clrender/camera.hpp>
#include <clrender/cluster.hpp>
#include <clrender/device.hpp>
#include <clrender/image.hpp>
#include <clrender/renderer.hpp>
#include <clrender/settings.hpp>
#include <clrender/volume.hpp>
#include <glm/vec3.hpp>
#include <memory>
#include <vector>

namespace clrender {

/// Pixels of one piece, the pipeline's unit of work: multiples of every
/// lane tile's size times 8 (the passes' blocks of tiles).
constexpr int kPieceRows = 32, kPieceColumns = 128;

/// A grid of `parts` bricks for a volume of `dims` voxels: `parts`
/// factored into primes, each (largest first) splitting the axis whose
/// bricks are longest (ties: z, then y; z-slabs are contiguous in memory,
/// which a CPU device marches in place). Throws InputError when the grid would have more
/// bricks than cells on an axis.
glm::ivec3 sort_last_grid(glm::ivec3 dims, int parts);

/// The voxels a renderer of brick `brick` (x fastest) of `grid` needs
/// for a render with `settings`: the brick with its ghost layer, widened
/// to whole blocks as Volume::part requires.
VoxelBox sort_last_box(glm::ivec3 dims, glm::dvec3 spacing, const RenderSettings& settings,
                       glm::ivec3 grid, int brick);

/// Which bricks each piece's rays can meet, and in which order.
struct SortLastPlan {
  struct Piece {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< pixels [x0, x1) x [y0, y1)
    std::vector<int> bricks;  ///< those of `order` whose pixels reach into it, in order
  };
  glm::ivec3 grid{1};
  int width = 0, height = 0;
  std::vector<int> order;     ///< every brick of `grid` (x fastest), front to back
  std::vector<Piece> pieces;  ///< row by row, left to right
};

/// The plan of one frame over `grid` (a Renderer marching these bricks
/// uses the same order and pixels).
SortLastPlan plan_sort_last(const Volume& volume, const Camera& camera,
                            const RenderSettings& settings, glm::ivec3 grid);

/// The state of the rays of `piece` of a `width`-wide image that have met
/// nothing yet (a miss, if nothing follows).
RayStates fresh_ray_states(int width, const SortLastPlan::Piece& piece);

/// Puts the pixels of `states` into `image` (rgba, depth; value where
/// `image.value` is not empty). `image` must be `states.width` wide and
/// hold them.
void store_ray_states(const RayStates& states, Image& image);

/// The sample count of every ray of `states`, summed.
std::uint64_t ray_samples(const RayStates& states);

/// What one participant's part of a sort-last frame cost.
struct SortLastTiming {
  double kernel_ms = 0.0;     ///< its ray-march kernels' time
  double march_ms = 0.0;      ///< wall time in Renderer::march
  double wait_ms = 0.0;       ///< wall time waiting for rays
  std::uint64_t samples = 0;  ///< samples its rays took
  /// Bytes of rays it handed on (finished rays: the image's floats only).
  std::uint64_t bytes_sent = 0;
};

/// Participant `me`'s part of one sort-last frame: the bricks b with
/// owner[b] == me of the grid tuning.bricks, marched on `renderer` (which
/// holds the volume, or a part storing them, and the transfer function;
/// begin_march is called here) piece by piece, each piece's rays taken
/// from the transport where another participant marched the run of its
/// chain in front and handed on after. Participant 0 also puts every
/// piece's finished rays into `image` (plan.width x plan.height, with a
/// value plane for blend modes; others pass nullptr). Written once for
/// threads (render_sort_last) and ranks (SceneSession over a Cluster).
SortLastTiming march_sort_last(Renderer& renderer, int me, const std::vector<int>& owner,
                               const SortLastPlan& plan, const Camera& camera,
                               const RenderSettings& settings, const RenderTuning& tuning,
                               RayTransport& transport, Image* image);

/// The image march_sort_last's participant 0 fills: no ray has met anything
/// yet (a miss everywhere).
Image sort_last_image(const RenderSettings& settings);

/// One frame over several renderers, one thread each: brick b of
/// `tuning.bricks` is marched by renderers[owner[b]], which must all hold
/// the volume (set_volume) and the transfer function. Equals
/// renderers[0]->render(camera, settings, tuning) up to float rounding
/// (tests/kernel/test_sort_last.cpp). `stats`: the kernels' time and the
/// samples, summed over the renderers.
Image render_sort_last(const std::vector<Renderer*>& renderers, const std::vector<int>& owner,
                       const Camera& camera, const RenderSettings& settings,
                       const RenderTuning& tuning, RenderStats* stats = nullptr);

/// One render over several devices of this process: sort-last, the grid
/// RenderTuning::bricks (or, left at 1, 1, 1, sort_last_grid of one brick a
/// device) dealt out to the devices in runs of consecutive bricks, one
/// thread a device. The same image as one device, up to float rounding.
/// The devices must outlive it. Not thread-safe (as Renderer).
class MultiDeviceRenderer {
 public:
  explicit MultiDeviceRenderer(const std::vector<Device*>& devices);
  ~MultiDeviceRenderer();
  MultiDeviceRenderer(MultiDeviceRenderer&&) noexcept;
  MultiDeviceRenderer& operator=(MultiDeviceRenderer&&) noexcept;

  void set_volume(const Volume& volume);
  void set_transfer_function(const TransferFunction& tf);
  Image render(const Camera& camera, const RenderSettings& settings,
               const RenderTuning& tuning = {});
  /// The devices' kernel time and samples, summed; the table statistics
  /// of the first device's.
  const RenderStats& last_stats() const;

 private:
  std::vector<std::unique_ptr<Renderer>> renderers_;
  RenderStats stats_;
};

}  // namespace clrender
