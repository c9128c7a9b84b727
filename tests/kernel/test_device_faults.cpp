// Device faults reported before anything is enqueued: a volume, table or
// image larger than the device allows (limits lowered on a real device),
// and no device matching the selector.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <string>

#include "cl/device_impl.hpp"

using namespace clrender;

namespace {

void expect_device_error(const std::function<void()>& f, std::initializer_list<const char*> parts) {
  try {
    f();
    ADD_FAILURE() << "no DeviceError";
  } catch (const DeviceError& e) {
    const std::string m = e.what();
    for (const char* p : parts) EXPECT_NE(m.find(p), std::string::npos) << p << ": " << m;
  }
}

}  // namespace

// A volume over the allocation limit is split into bricks (test_bricks.cpp);
// one whose smallest bricks still exceed it is refused before anything is
// enqueued, naming the brick.
TEST(DeviceFaults, VolumeWhoseBricksExceedTheAllocationLimitIsRefusedBeforeUpload) {
  Device device;
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 16);  // 16 KiB
  device.impl().info.max_alloc_bytes = 256;
  Renderer renderer(device);
  renderer.set_volume(volume);
  expect_device_error([&] { renderer.render(Camera{}, RenderSettings{}); },
                      {"volume brick of", "256 bytes", "CL_DEVICE_MAX_MEM_ALLOC_SIZE"});
}

TEST(DeviceFaults, RenderOverTheLimitsIsRefusedBeforeEnqueueing) {
  Device device;
  Renderer renderer(device);
  renderer.set_volume(Volume::from_field(ProceduralField{FieldKind::Ramp}, 16));
  Camera camera;
  RenderSettings settings;
  settings.width = settings.height = 64;
  settings.table_size = 1024;  // 1024 * 1026 * 16 bytes, about 16 MiB
  DeviceInfo& info = device.impl().info;
  const DeviceInfo real = info;
  info.max_alloc_bytes = 8 << 20;
  expect_device_error([&] { renderer.render(camera, settings); },
                      {"pre-integration table of 16809984 bytes", "CL_DEVICE_MAX_MEM_ALLOC_SIZE"});
  EXPECT_FALSE(renderer.last_stats().table_rebuilt);
  info = real;
  info.global_mem_bytes = 10 << 20;
  expect_device_error([&] { renderer.render(camera, settings); },
                      {"the render needs", "pre-integration table 16.0 MiB", "image 0.1 MiB",
                       "10485760 bytes", "CL_DEVICE_GLOBAL_MEM_SIZE"});
  // With the real limits the same render works.
  info = real;
  EXPECT_NO_THROW(renderer.render(camera, settings));
}

TEST(DeviceFaults, NoMatchingDeviceListsWhatExists) {
  const std::vector<DeviceInfo> all = list_devices();
  ASSERT_FALSE(all.empty());
  expect_device_error(
      [] {
        Device d(DeviceSelector{"no-such-device-anywhere", std::nullopt});
      },
      {"no OpenCL device matches name 'no-such-device-anywhere'",
       "available:", all[0].device_name.c_str()});
}
