// Device memory limits (host/cl/device_limits.cpp) with invented limits: a
// buffer over CL_DEVICE_MAX_MEM_ALLOC_SIZE, or a render over
// CL_DEVICE_GLOBAL_MEM_SIZE, is refused with the limit named.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <string>

#include "cl/device_limits.hpp"

using namespace clrender;
using clrender::detail::Allocation;

namespace {

DeviceInfo fake_device(unsigned long long max_alloc, unsigned long long global) {
  DeviceInfo d{};
  d.device_name = "Tiny Test Device";
  d.max_alloc_bytes = max_alloc;
  d.global_mem_bytes = global;
  return d;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const DeviceError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no DeviceError";
  return "";
}

}  // namespace

TEST(DeviceLimits, AllocationAtTheLimitPassesOneByteMoreIsRefused) {
  const DeviceInfo d = fake_device(1 << 20, 4 << 20);
  EXPECT_NO_THROW(detail::check_allocation(d, 1 << 20, "volume"));
  const std::string m = message_of([&] { detail::check_allocation(d, (1 << 20) + 1, "volume"); });
  for (const char* part : {"volume of 1048577 bytes", "1048576 bytes", "1.0 MiB",
                           "CL_DEVICE_MAX_MEM_ALLOC_SIZE", "Tiny Test Device"}) {
    EXPECT_NE(m.find(part), std::string::npos) << part << " missing from: " << m;
  }
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

TEST(DeviceLimits, BuffersTogetherOverGlobalMemoryAreRefusedAndListed) {
  const DeviceInfo d = fake_device(3 << 20, 4 << 20);
  EXPECT_NO_THROW(detail::check_device_memory(d, {{"volume", 2 << 20}, {"image", 2 << 20}}));
  const std::string m = message_of([&] {
    detail::check_device_memory(d, {{"volume", 3 << 20}, {"image", 1 << 20}, {"table", 1}});
  });
  for (const char* part : {"4194305 bytes", "volume 3.0 MiB", "image 1.0 MiB",
                           "CL_DEVICE_GLOBAL_MEM_SIZE", "4194304 bytes"}) {
    EXPECT_NE(m.find(part), std::string::npos) << part << " missing from: " << m;
  }
  // One buffer over the allocation limit is named as such, first.
  const std::string one = message_of([&] {
    detail::check_device_memory(d, {{"table", (3 << 20) + 1}});
  });
  EXPECT_NE(one.find("table of 3145729 bytes"), std::string::npos) << one;
  EXPECT_NE(one.find("CL_DEVICE_MAX_MEM_ALLOC_SIZE"), std::string::npos) << one;
}
