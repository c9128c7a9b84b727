#pragma once
// Device memory limits, checked on the host before anything is allocated or
// enqueued, so an oversized volume, table or image fails with a message that
// names the limit instead of an OpenCL error code in the middle of a render.
// Pure functions of DeviceInfo, so tests can hand them invented limits.
#include <clrender/device.hpp>
#include <cstddef>
#include <vector>

namespace clrender::detail {

/// One device buffer a render needs.
struct Allocation {
  const char* what;
  std::size_t bytes;
};

/// Throws DeviceError naming CL_DEVICE_MAX_MEM_ALLOC_SIZE when one buffer of
/// `bytes` exceeds the device's largest allocation.
void check_allocation(const DeviceInfo& info, std::size_t bytes, const char* what);

/// Throws DeviceError naming CL_DEVICE_GLOBAL_MEM_SIZE when the buffers a
/// render holds at once exceed the device's global memory, and
/// check_allocation's error for the first single buffer that is too large.
void check_device_memory(const DeviceInfo& info, const std::vector<Allocation>& buffers);

}  // namespace clrender::detail
