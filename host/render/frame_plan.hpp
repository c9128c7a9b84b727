#pragma once
// What a render does, decided before anything touches a device: whether the
// volume is marched whole or in bricks, whether the bricks stream through
// the device, the layout of the voxels, the lanes, the prefetch distance,
// whether empty-space skipping may be compiled in, and the device memory the
// render holds at once. A pure function of the volume, the settings, the
// tuning and the device's DeviceInfo (tests/unit/test_frame_plan.cpp hands it
// invented devices).
#include <clrender/device.hpp>
#include <clrender/renderer.hpp>
#include <clrender/settings.hpp>
#include <clrender/volume.hpp>
#include <cstddef>
#include <glm/vec3.hpp>
#include <vector>

#include "cl/device_limits.hpp"
#include "render/bricks.hpp"
#include "render/kernel_params.hpp"

namespace clrender::detail {

/// 16-byte rows (float4) of a ray's state per pixel between brick passes
/// (kernels/raymarch.cl's carry: CLR_RAY_STATE_FIELDS, RayStates::kFloats floats).
constexpr std::size_t kCarryPerPixel = CLR_RAY_FLOATS / 4;
static_assert(kCarryPerPixel * 4 == RayStates::kFloats, "the carry holds a RayStates pixel");

/// Bytes of the carried ray state of `pixels` pixels.
constexpr std::size_t carry_bytes(std::size_t pixels) {
  return kCarryPerPixel * pixels * sizeof(Float4);
}

/// Device memory a render keeps free beside its bricks before they stream
/// (out of core) instead of all staying on the device.
constexpr std::size_t kStreamingHeadroomBytes = std::size_t(64) << 20;

/// Empty-space skipping under composite is compiled in only where at least
/// this fraction of the macro-cells is empty: the check costs about 15 % per
/// segment on PoCL where nothing is empty (measured on the Coulomb scene).
constexpr double kSkipFromEmptyFraction = 0.1;

/// The bytes of the unbricked volume on the device in the layout
/// `voxel_block` (0: linear, its stored voxels as they are).
std::size_t device_volume_bytes(const Volume& volume, int voxel_block);

struct FramePlan {
  std::size_t pixels = 0;
  int ghost = 0;           ///< voxels of ghost layer per brick (brick_ghost)
  glm::ivec3 grid{1};      ///< bricks per axis
  bool streaming = false;  ///< the bricks pass through the device one at a time
  /// Bricked: the stored bricks of `grid` (stored_bricks), x fastest.
  std::vector<Brick> bricks;
  Tile tile{1, 1};  ///< the pixels of one work-item (lane_tile of march.lanes)
  /// The kernel's variant but for skip_empty, which needs the empty
  /// fraction (compile_skipping): lanes, bricked (one pass per brick:
  /// a grid of more than one, or sort-last), voxel_block (unbricked: the
  /// layout, CLR_VOXEL_BLOCK) and prefetch (CLR_PREFETCH).
  MarchVariant march;
  bool blend = false;          ///< a blend mode (max, min, average): per-pixel values
  bool preintegrated = false;  ///< a pre-integration table
  /// Composite may skip empty macro-cells (uses_empty_space_skipping):
  /// their flags are built, and compiled in by the empty fraction.
  bool skip_cells = false;
  /// Blend max and min skip cells by their value ranges: always compiled
  /// in where allowed (they decide per ray as they go, so no fraction is known).
  bool skip_ranges = false;
  /// Everything the render holds on the device at once (checked against
  /// the device's limits by plan_frame).
  std::vector<Allocation> buffers;
};

/// The plan of a render of `volume` with these settings and tuning on a
/// device described by `device`. `march_bricks`: sort-last (Renderer::
/// begin_march): only these bricks of tuning.bricks are marched here, and
/// the volume may be a part that stores them. Throws InputError for a
/// render that cannot be done (sort-last of a closed-form field, a
/// closed-form field's grid or a brick over kMaxBrickVoxels), Error for a
/// part rendered whole or missing a brick, and check_device_memory's
/// DeviceError when the buffers exceed the device's memory.
FramePlan plan_frame(const Volume& volume, const RenderSettings& settings,
                     const RenderTuning& tuning, const DeviceInfo& device,
                     const std::vector<int>* march_bricks = nullptr);

/// The second step, once the transfer function's empty macro-cells are
/// known (`empty_fraction` of them; composite only): whether the kernel is
/// built with empty-space skipping.
bool compile_skipping(const FramePlan& plan, double empty_fraction);

}  // namespace clrender::detail
