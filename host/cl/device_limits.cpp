#include "cl/device_limits.hpp"

#include <clrender/error.hpp>
#include <sstream>

#include "cl/cl_bindings.hpp"

namespace clrender::detail {
namespace {

std::string mib(unsigned long long bytes) {
  std::ostringstream m;
  m.precision(1);
  m << std::fixed << double(bytes) / double(1 << 20) << " MiB";
  return m.str();
}

}  // namespace

void check_allocation(const DeviceInfo& info, std::size_t bytes, const char* what) {
  if (bytes <= info.max_alloc_bytes) return;
  std::ostringstream m;
  m << what << " of " << bytes << " bytes (" << mib(bytes)
    << ") exceeds the device's largest allocation (" << info.max_alloc_bytes << " bytes, "
    << mib(info.max_alloc_bytes) << ", CL_DEVICE_MAX_MEM_ALLOC_SIZE of " << info.device_name << ")";
  throw DeviceError(m.str(), CL_INVALID_BUFFER_SIZE);
}

void check_device_memory(const DeviceInfo& info, const std::vector<Allocation>& buffers) {
  unsigned long long total = 0;
  for (const Allocation& a : buffers) {
    check_allocation(info, a.bytes, a.what);
    total += a.bytes;
  }
  if (total <= info.global_mem_bytes) return;
  std::ostringstream m;
  m << "the render needs " << total << " bytes (" << mib(total) << ") of device memory:";
  const char* sep = " ";
  for (const Allocation& a : buffers) {
    m << sep << a.what << " " << mib(a.bytes);
    sep = ", ";
  }
  m << "; more than the device has (" << info.global_mem_bytes << " bytes, "
    << mib(info.global_mem_bytes) << ", CL_DEVICE_GLOBAL_MEM_SIZE of " << info.device_name << ")";
  throw DeviceError(m.str(), CL_MEM_OBJECT_ALLOCATION_FAILURE);
}

}  // namespace clrender::detail
