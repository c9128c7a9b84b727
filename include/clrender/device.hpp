#pragma once
/// \file device.hpp
/// OpenCL platform and device choice. No OpenCL header leaks out.

#include <memory>
#include <string>
#include <vector>

namespace clrender {

struct DeviceInfo {
  int platform_index;
  int device_index;
  std::string platform_name;
  std::string device_name;
  std::string type;  ///< "cpu", "gpu", "accelerator", "other"
  std::string version;
  unsigned long long global_mem_bytes;
  unsigned long long max_alloc_bytes;
  unsigned compute_units;
};

/// Lists every device of every platform (empty when no platform exists).
std::vector<DeviceInfo> list_devices();

/// How to choose a device. `name` matches case-insensitively as a substring
/// of "platform device"; `type` is "cpu", "gpu", "accelerator" or "" (any).
/// Empty selector fields fall back to the environment variables
/// CLRENDER_DEVICE and CLRENDER_DEVICE_TYPE, then to the first GPU, then the
/// first device.
struct DeviceSelector {
  std::string name;
  std::string type;
};

namespace detail {
struct DeviceImpl;
}

/// An OpenCL device with its context, profiling-enabled queue and program
/// cache. Movable, not copyable. Thread-safe: renderers on several threads
/// may share one Device (OpenCL calls are thread-safe and the program cache
/// is locked); it must outlive them, and must not be moved while in use.
class Device {
 public:
  explicit Device(const DeviceSelector& selector = {});
  ~Device();
  Device(Device&&) noexcept;
  Device& operator=(Device&&) noexcept;

  const DeviceInfo& info() const;
  std::string description() const;  ///< "platform / device"

  detail::DeviceImpl& impl() { return *impl_; }

 private:
  std::unique_ptr<detail::DeviceImpl> impl_;
};

}  // namespace clrender
