#include "render/device_volume.hpp"

#include <algorithm>
#include <clrender/error.hpp>
#include <string>

#include "cl/buffers.hpp"
#include "cl/device_limits.hpp"
#include "core/voxel_memory.hpp"
#include "render/voxel_layout.hpp"

namespace clrender::detail {
namespace {
// The alignment at which a CPU device uses the volume's own memory
// (CL_MEM_USE_HOST_PTR): a page, which also meets every device's
// CL_DEVICE_MEM_BASE_ADDR_ALIGN.
constexpr std::uintptr_t kVoxelAlignment = 4096;
}  // namespace

DeviceVolume::DeviceVolume(DeviceImpl& dev, const Volume& volume)
    : dev_(&dev), volume_(volume), macro_(build_macro_grid(volume)) {}

// A CPU device reads page-aligned voxels where they are (the readers of
// uncompressed files put them there, io::allocate_voxels): no second copy of
// the volume in host memory. `volume_` keeps them alive, and nothing writes
// them. Elsewhere the device gets a copy. In the blocked layout (voxel_block
// > 0, voxel_layout.hpp) it always gets a copy, written once on the host
// (where a CPU device then reads it).
const cl::Buffer& DeviceVolume::whole(int voxel_block) {
  if (whole_() && whole_block_ == voxel_block) return whole_;
  whole_ = cl::Buffer();
  blocked_voxels_.reset();
  whole_block_ = voxel_block;
  if (voxel_block > 0) {
    const std::size_t bytes = device_volume_bytes(volume_, voxel_block);
    check_allocation(dev_->info, bytes, "volume (blocked)");
    std::shared_ptr<std::byte> blocked = allocate_voxel_memory(bytes);
    if (!blocked) {
      throw Error("Renderer: out of host memory for the blocked volume's " + std::to_string(bytes) +
                  " bytes");
    }
    write_blocked_voxels(volume_, voxel_block, blocked.get());
    if (dev_->info.type == DeviceType::CPU) {
      whole_ = cl_call("clCreateBuffer (volume, blocked)", [&] {
        return cl::Buffer(dev_->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes,
                          blocked.get());
      });
      blocked_voxels_ = std::move(blocked);
    } else {
      whole_ = make_buffer(dev_->context, blocked.get(), bytes, "clCreateBuffer (volume)");
    }
    return whole_;
  }
  const std::size_t bytes = volume_.bytes().size();
  check_allocation(dev_->info, bytes, "volume");
  const std::byte* voxels = volume_.bytes().data();
  const bool in_place = dev_->info.type == DeviceType::CPU &&
                        reinterpret_cast<std::uintptr_t>(voxels) % kVoxelAlignment == 0;
  if (in_place) {
    whole_ = cl_call("clCreateBuffer (volume)", [&] {
      return cl::Buffer(dev_->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes,
                        const_cast<std::byte*>(voxels));
    });
  } else {
    whole_ = make_buffer(dev_->context, voxels, bytes, "clCreateBuffer (volume)");
  }
  return whole_;
}

void DeviceVolume::use_bricks(const FramePlan& plan) {
  if (!plan.streaming && brick_grid_ == plan.grid && brick_ghost_ == plan.ghost &&
      !brick_buffers_.empty()) {
    return;
  }
  brick_buffers_.clear();
  brick_grid_ = glm::ivec3(0);
  bricks_ = plan.bricks;
  if (plan.streaming) return;
  brick_buffers_.resize(bricks_.size());
  brick_grid_ = plan.grid;
  brick_ghost_ = plan.ghost;
}

const cl::Buffer& DeviceVolume::brick_buffer(std::size_t index) {
  if (!brick_buffers_[index]()) brick_buffers_[index] = upload_brick(bricks_[index]);
  return brick_buffers_[index];
}

// On a CPU, a slab of page-aligned voxels is used in place (as whole() does
// with the whole volume); anything else is copied from the volume's voxels
// by rectangle.
cl::Buffer DeviceVolume::upload_brick(const Brick& b) {
  check_stored(volume_, b);
  const std::size_t es = voxel_size(volume_.type());
  const VoxelBox box = volume_.stored();
  const glm::ivec3 n = box.dims, at = b.origin - box.lo;
  const std::size_t bytes = brick_bytes(b, volume_.type());
  check_allocation(dev_->info, bytes, "volume brick");
  if (dev_->info.type == DeviceType::CPU && stored_slab(volume_, b)) {
    const std::byte* start =
        volume_.bytes().data() + std::size_t(at.z) * std::size_t(n.x) * n.y * es;
    if (reinterpret_cast<std::uintptr_t>(start) % kVoxelAlignment == 0) {
      return cl_call("clCreateBuffer (brick)", [&] {
        return cl::Buffer(dev_->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes,
                          const_cast<std::byte*>(start));
      });
    }
  }
  cl::Buffer buffer = cl_call("clCreateBuffer (brick)",
                              [&] { return cl::Buffer(dev_->context, CL_MEM_READ_ONLY, bytes); });
  cl_call("clEnqueueWriteBufferRect (brick)", [&] {
    return dev_->queue.enqueueWriteBufferRect(
        buffer, CL_TRUE, {0, 0, 0}, {std::size_t(at.x) * es, std::size_t(at.y), std::size_t(at.z)},
        {std::size_t(b.dims.x) * es, std::size_t(b.dims.y), std::size_t(b.dims.z)},
        std::size_t(b.dims.x) * es, std::size_t(b.dims.x) * es * b.dims.y, std::size_t(n.x) * es,
        std::size_t(n.x) * es * n.y, volume_.bytes().data());
  });
  return buffer;
}

void DeviceVolume::store_skip(const SkipKey& key, const std::vector<std::uint8_t>& flags) {
  const std::vector<std::uint8_t> distances = empty_distances(macro_.dims, flags);
  skip_.store(
      key, make_buffer(dev_->context, distances.data(), distances.size(), "clCreateBuffer (skip)"));
  empty_fraction_ = double(std::count(flags.begin(), flags.end(), 1)) / double(flags.size());
}

const cl::Buffer& DeviceVolume::cell_ranges() {
  if (cell_ranges_()) return cell_ranges_;
  std::vector<float> ranges(2 * macro_.lo.size());
  for (std::size_t c = 0; c < macro_.lo.size(); ++c) {
    ranges[2 * c] = macro_.lo[c];
    ranges[2 * c + 1] = macro_.hi[c];
  }
  cell_ranges_ = make_buffer(dev_->context, ranges.data(), ranges.size() * sizeof(float),
                             "clCreateBuffer (cell ranges)");
  return cell_ranges_;
}

}  // namespace clrender::detail
