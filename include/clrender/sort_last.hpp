#pragma once
/// \file sort_last.hpp
/// Sort-last rendering: a volume's bricks spread over several renderers
/// (devices in one process, or MPI ranks, tools/clrender/mpi_render.cpp),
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
#include <clrender/image.hpp>
#include <clrender/renderer.hpp>
#include <clrender/settings.hpp>
#include <clrender/volume.hpp>
#include <glm/vec3.hpp>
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

/// One frame over several renderers, one thread each: brick b of
/// `tuning.bricks` is marched by renderers[owner[b]], which must all hold
/// the volume (set_volume) and the transfer function. Equals
/// renderers[0]->render(camera, settings, tuning) up to float rounding
/// (tests/kernel/test_sort_last.cpp). `stats`: the kernels' time and the
/// samples, summed over the renderers.
Image render_sort_last(const std::vector<Renderer*>& renderers, const std::vector<int>& owner,
                       const Camera& camera, const RenderSettings& settings,
                       const RenderTuning& tuning, RenderStats* stats = nullptr);

}  // namespace clrender
