#pragma once
// Bricks (RenderTuning::bricks): the volume split into a grid of bricks,
// each stored with a ghost layer, marched one pass per brick in visibility
// order (kernels/raymarch.cl, CLR_BRICKED).
#include <clrender/camera.hpp>
#include <clrender/settings.hpp>
#include <clrender/volume.hpp>
#include <glm/vec3.hpp>
#include <vector>

namespace clrender::detail {

struct Brick {
  glm::ivec3 index{0};  ///< in the brick grid
  /// The segments it owns start in [own_lo, own_hi) (voxel index space);
  /// on the volume's outer faces the bound is infinite (open_lo/hi).
  glm::ivec3 own_lo{0}, own_hi{0};
  glm::bvec3 open_lo{false}, open_hi{false};
  /// The voxels it stores: origin .. origin + dims - 1 (owned and ghost).
  glm::ivec3 origin{0}, dims{0};
};

/// Voxels of ghost layer each brick needs on every side for a render with
/// `settings`: a segment starting in the brick ends up to one step
/// further, its sample's cell reaches one voxel more, and one for rounding.
int brick_ghost(const Volume& volume, const RenderSettings& settings);
int brick_ghost(glm::dvec3 spacing, const RenderSettings& settings);

/// The grid of bricks `grid` for a volume of `dims` voxels: along an axis
/// of n voxels, brick b of B owns the cells floor(b (n-1) / B) up to
/// floor((b+1) (n-1) / B), so neighbours share a face. Throws InputError
/// when an axis has more bricks than cells. x fastest.
std::vector<Brick> split_bricks(glm::ivec3 dims, glm::ivec3 grid, int ghost);

/// Most voxels of one brick (or of an unbricked volume): the kernels index
/// voxels with 32-bit offsets.
constexpr std::size_t kMaxBrickVoxels = (std::size_t(1) << 31) - 1;

/// The fewest bricks, from `requested` on, whose largest stored brick fits
/// `max_bytes` and kMaxBrickVoxels: `requested` where it already does.
/// `slabs`: split z only, so that every brick is a contiguous slab of the
/// volume's memory (which a CPU device uses in place), as long as z allows;
/// else the longest brick axis is halved, again and again.
glm::ivec3 fitting_bricks(const Volume& volume, glm::ivec3 requested, int ghost,
                          unsigned long long max_bytes, bool slabs);

/// The bricks of `grid` with `ghost` voxels of ghost layer (split_bricks)
/// as `volume` stores them: of a part of a volume (Volume::part), those it
/// holds are stored as the part's whole box (its voxels as they are), which
/// holds their ghost layers.
std::vector<Brick> stored_bricks(const Volume& volume, glm::ivec3 grid, int ghost);

/// Throws Error unless `volume` (a part of one: Volume::part) stores brick `b`.
void check_stored(const Volume& volume, const Brick& b);

/// Whether brick `b` is a contiguous slab of the stored voxels of `volume`
/// (which a CPU device may use in place).
bool stored_slab(const Volume& volume, const Brick& b);

/// Bytes of brick `b`'s stored voxels.
std::size_t brick_bytes(const Brick& b, VoxelType type);

/// Bytes of the largest stored brick.
std::size_t largest_brick_bytes(const std::vector<Brick>& bricks, VoxelType type);

/// The bricks of `grid` in an order in which every ray meets them front
/// to back: a k-d split of the grid, the half on the eye's side of each
/// plane first (perspective), or the half the rays enter first
/// (orthographic, along `forward`). Positions are in voxel index space.
std::vector<int> visibility_order(const std::vector<Brick>& bricks, glm::ivec3 grid,
                                  bool perspective, glm::dvec3 eye_idx, glm::dvec3 forward_idx);

/// Pixels [x0, x1) x [y0, y1) of an image.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// A rectangle of pixels holding every pixel whose ray can meet the box
/// [lo, hi] (world), with a margin of two pixels; the whole image where
/// the box reaches behind the eye (perspective).
PixelRect screen_rect(const RayFrame& frame, glm::dvec3 lo, glm::dvec3 hi, int width, int height);

/// The pixels whose rays can meet the cells brick `b` owns (screen_rect
/// of its owned box) in `frame`.
PixelRect brick_rect(const Volume& volume, const RayFrame& frame, const Brick& b, int width,
                     int height);

/// visibility_order for the eye and direction of `frame`.
std::vector<int> frame_order(const Volume& volume, const RayFrame& frame,
                             const std::vector<Brick>& bricks, glm::ivec3 grid);

}  // namespace clrender::detail
