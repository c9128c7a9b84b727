#include "render/frame_plan.hpp"

#include <algorithm>
#include <clrender/error.hpp>
#include <string>

#include "render/preintegration.hpp"
#include "render/voxel_layout.hpp"

namespace clrender::detail {
namespace {

// The layout of the unbricked volume on the device: blocked where the
// tuning asks for it and its copy fits one allocation and 32-bit indices.
int voxel_block(const Volume& volume, const RenderSettings& settings, const RenderTuning& tuning,
                const DeviceInfo& device) {
  if (tuning.voxel_layout != VoxelLayout::Blocked) return 0;
  if (field_option(volume, settings) != CLR_FIELD_GRID) return 0;
  if (blocked_voxel_count(volume.dims(), kVoxelBlock) > kMaxBrickVoxels ||
      device_volume_bytes(volume, kVoxelBlock) > device.max_alloc_bytes) {
    return 0;
  }
  return kVoxelBlock;
}

// The bricks of the plan's grid, the device buffers they need, and whether
// they stream (`march_bricks`: sort-last's, which never stream).
void plan_bricks(FramePlan& plan, const Volume& volume, bool cpu, unsigned long long global_mem,
                 const std::vector<int>* march_bricks) {
  plan.bricks = stored_bricks(volume, plan.grid, plan.ghost);
  std::size_t total = 0, largest = 0;
  for (std::size_t i = 0; i < plan.bricks.size(); ++i) {
    const Brick& b = plan.bricks[i];
    if (march_bricks &&
        std::find(march_bricks->begin(), march_bricks->end(), int(i)) == march_bricks->end()) {
      continue;
    }
    check_stored(volume, b);
    const std::size_t bytes = brick_bytes(b, volume.type());
    if (bytes / voxel_size(volume.type()) > kMaxBrickVoxels) {
      throw InputError("bricks of " + std::to_string(bytes / voxel_size(volume.type())) +
                       " voxels are too large (at most 2^31 - 1 each): ask for more bricks");
    }
    if (cpu && stored_slab(volume, b)) continue;  // used in place
    total += bytes;
    largest = std::max(largest, bytes);
    plan.buffers.push_back({"volume brick", bytes});
  }
  // Bricks the device's memory cannot hold all at once stream through it
  // (out of core): each is uploaded for its pass and released after.
  const std::size_t others = carry_bytes(plan.pixels) + kStreamingHeadroomBytes;
  if (!march_bricks && total + others > global_mem) {
    plan.streaming = true;
    plan.buffers = {{"volume brick", largest}};
  }
  plan.buffers.push_back({"brick carry", carry_bytes(plan.pixels)});
}

// The buffers of the tables and the frame, after the volume's.
void plan_frame_buffers(FramePlan& plan, const RenderSettings& s, const RenderTuning& t) {
  const std::size_t pixels = plan.pixels;
  plan.buffers.insert(plan.buffers.end(),
                      {{"transfer-function table", std::size_t(t.tf_table_size) * sizeof(Float4)},
                       {"image", pixels * sizeof(Float4)},
                       {"depth", pixels * sizeof(float)},
                       {"sample counts", pixels * sizeof(std::uint32_t)}});
  if (plan.blend) plan.buffers.push_back({"values", pixels * sizeof(float)});
  if (plan.preintegrated) {
    const std::size_t n = std::size_t(s.table_size);
    plan.buffers.push_back(
        s.integral == Integral::ScaleInvariant
            ? Allocation{"pre-integration table", si_table_entries(s.table_size) * sizeof(Float4)}
            : Allocation{"standard 3D pre-integration table",
                         n * n * std::size_t(s.table_depth) * sizeof(Float4)});
  }
}

}  // namespace

std::size_t device_volume_bytes(const Volume& volume, int voxel_block) {
  if (voxel_block == 0) return volume.bytes().size();
  return blocked_voxel_count(volume.dims(), voxel_block) * voxel_size(volume.type());
}

FramePlan plan_frame(const Volume& volume, const RenderSettings& settings,
                     const RenderTuning& tuning, const DeviceInfo& device,
                     const std::vector<int>* march_bricks) {
  FramePlan plan;
  plan.pixels = std::size_t(settings.width) * settings.height;
  plan.blend = settings.blend != Blend::Composite;
  plan.preintegrated = settings.classification == Classification::Preintegrated;
  // Bricks: as asked, or as few as let each fit one device allocation
  // (grids only: closed-form fields read no voxels).
  plan.ghost = brick_ghost(volume, settings);
  const bool cpu = device.type == DeviceType::CPU;
  const bool grid_field = field_option(volume, settings) == CLR_FIELD_GRID;
  if (march_bricks) {
    if (!grid_field) {
      throw InputError("sort-last rendering needs a voxel grid (field evaluation 'grid')");
    }
    plan.grid = tuning.bricks;
  } else if (grid_field) {
    // On CPUs, z-slabs: the device reads them in place.
    plan.grid = fitting_bricks(volume, tuning.bricks, plan.ghost, device.max_alloc_bytes,
                               cpu && tuning.bricks == glm::ivec3(1));
  } else if (volume.voxel_count() > kMaxBrickVoxels) {
    throw InputError("volume of " + std::to_string(volume.voxel_count()) +
                     " voxels is too large for a closed-form field's grid (at most 2^31 - 1)");
  }
  plan.march.bricked = march_bricks || plan.grid != glm::ivec3(1);
  if (volume.is_part() && !march_bricks) {
    throw Error("Renderer::render: the volume is a part of one (Volume::part): march its bricks");
  }
  if (plan.march.bricked) {
    plan_bricks(plan, volume, cpu, device.global_mem_bytes, march_bricks);
  } else {
    plan.march.voxel_block = voxel_block(volume, settings, tuning, device);
    plan.buffers.push_back({"volume", device_volume_bytes(volume, plan.march.voxel_block)});
  }
  plan_frame_buffers(plan, settings, tuning);
  check_device_memory(device, plan.buffers);

  const bool skipping = uses_empty_space_skipping(volume, settings, tuning);
  plan.skip_cells = skipping && settings.blend == Blend::Composite;
  plan.skip_ranges = skipping && (settings.blend == Blend::Max || settings.blend == Blend::Min);
  plan.march.lanes = rays_per_item(tuning, cpu);
  plan.tile = lane_tile(plan.march.lanes);
  plan.march.prefetch = grid_field ? prefetch_distance(tuning, cpu, volume.bytes().size()) : 0;
  return plan;
}

bool compile_skipping(const FramePlan& plan, double empty_fraction) {
  return plan.skip_ranges || (plan.skip_cells && empty_fraction >= kSkipFromEmptyFraction);
}

}  // namespace clrender::detail
