#pragma once
// Host side of the parameter block shared with the kernels.
#include <clrender/camera.hpp>
#include <clrender/settings.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <cstddef>
#include <string>
#include <vector>

#include "shared_types.h"

namespace clrender::detail {

static_assert(sizeof(Float4) == 16 && sizeof(Int4) == 16, "vector types must be 16 bytes");
// Every field's offset is compared with the device's by
// tests/kernel/test_layout.cpp (from the one list, CLR_RENDER_PARAMS_FIELDS).
static_assert(sizeof(RenderParams) % 16 == 0, "the block is an array of 16-byte rows");

/// Fills the kernel parameters for one render.
RenderParams make_render_params(const Volume& volume, const TransferFunction& tf,
                                const Camera& camera, const RenderSettings& settings,
                                const RenderTuning& tuning = {});

/// The transfer function sampled at n evenly spaced normalised positions
/// (r, g, b, attenuation), for linear interpolation on the device.
std::vector<Float4> resample_transfer_function(const TransferFunction& tf, int n);

/// The transfer function the kernels see: under the standard integral the
/// isosurfaces become attenuation peaks (RenderSettings::iso_peak_width).
TransferFunction effective_transfer_function(const TransferFunction& tf, const Volume& volume,
                                             const RenderSettings& settings);

/// Isosurfaces for the kernel, sorted by value, opacity-0 ones dropped:
/// (normalised value, opacity, 0, 0), (r, g, b, 0) per isosurface.
std::vector<Float4> isosurface_block(const TransferFunction& tf, const Volume& volume);

/// The half-spaces n . x <= D that clip the rays, as (unit n, D): the
/// clipping planes, then the crop box's six faces.
std::vector<Float4> clip_half_spaces(const RenderSettings& settings);

/// Whether macro-cells may be skipped (voxel grids, when enabled; composite
/// skips cells without attenuation, blend max and min cells that cannot
/// change the extreme, average none).
bool uses_empty_space_skipping(const Volume& volume, const RenderSettings& settings,
                               const RenderTuning& tuning);
/// How far (normalised) a skipped cell's value range must stay from any
/// attenuation: the reach of table interpolation.
double skip_margin(const RenderSettings& settings, const RenderTuning& tuning);

/// The lights in world space, (direction towards the light, colour times
/// intensity) per light; the default headlight when none are set.
std::vector<Float4> world_lights(const Camera& camera, const Volume& volume,
                                 const RenderSettings& settings);

/// The FIELD build option for a volume under the given settings.
int field_option(const Volume& volume, const RenderSettings& settings);

/// The CLR_BLEND build option (CLR_BLEND_*) for the settings.
int blend_option(const RenderSettings& settings);

/// Rays per work-item (kernels/lanes.clh) for the settings on a device:
/// RenderTuning::rays_per_item, or 16 on a CPU and 1 elsewhere when 0.
int rays_per_item(const RenderTuning& tuning, bool cpu_device);
/// The pixel tile one work-item covers (TILE_W x TILE_H in lanes.clh).
struct Tile {
  int width, height;
};
Tile lane_tile(int lanes);

/// Volumes from this many bytes on are prefetched on CPUs by default: a
/// 256^3 uint16 volume (32 MiB) sits in a CPU's caches, and prefetching
/// only cost it about 5 %; from 512^3 (256 MiB) on it gained up to 30 %
/// (docs/api.md, "Locality").
constexpr std::size_t kPrefetchFromBytes = std::size_t(64) << 20;

/// Segments ahead to prefetch (CLR_PREFETCH) on a device, for a volume of
/// `volume_bytes`: RenderTuning::prefetch_distance, or when that is -1, 4
/// on a CPU for volumes of kPrefetchFromBytes or more, else 0.
int prefetch_distance(const RenderTuning& tuning, bool cpu_device, std::size_t volume_bytes);

/// What a ray-march kernel is built for besides the settings.
struct MarchVariant {
  bool skip_empty = false;  ///< empty-space skipping compiled in
  int lanes = 1;            ///< rays per work-item
  bool bricked = false;     ///< one pass per brick (CLR_BRICKED)
  int voxel_block = 0;      ///< 0 linear voxels, else blocks of this many cells (CLR_VOXEL_BLOCK)
  int prefetch = 0;         ///< segments ahead to prefetch, 0 none (CLR_PREFETCH)
};

/// The kernel's build options for a volume, settings and variant.
std::string raymarch_options(const Volume& volume, const RenderSettings& settings,
                             const RenderTuning& tuning = {}, const MarchVariant& variant = {});

/// World-space sampling distance: step_voxels times the smallest spacing.
double step_world(const Volume& volume, const RenderSettings& settings);

}  // namespace clrender::detail
