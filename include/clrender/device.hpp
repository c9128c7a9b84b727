#pragma once
/// \file device.hpp
/// OpenCL platform and device choice. No OpenCL header leaks out.

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace clrender {

/// The kind of an OpenCL device (CL_DEVICE_TYPE); Other covers custom ones.
enum class DeviceType { CPU, GPU, Accelerator, Other };

/// "cpu", "gpu", "accelerator", "other".
const char* to_string(DeviceType type);

/// Parses "cpu", "gpu", "accelerator" or "other", in any case; otherwise
/// InputError "WHAT: device type 'TEXT' is not one of cpu, gpu, accelerator,
/// other" (`what` names the flag or variable).
DeviceType parse_device_type(const std::string& text, const std::string& what);

struct DeviceInfo {
  int platform_index;
  int device_index;
  std::string platform_name;
  std::string device_name;
  DeviceType type = DeviceType::Other;
  std::string version;
  unsigned long long global_mem_bytes;
  unsigned long long max_alloc_bytes;
  unsigned compute_units;
};

/// Lists every device of every platform (empty when no platform exists).
std::vector<DeviceInfo> list_devices();

/// How to choose a device. `name` matches case-insensitively as a substring
/// of "platform device"; `type` is the kind wanted, or none (any). An empty
/// name and no type fall back to the environment variables CLRENDER_DEVICE
/// and CLRENDER_DEVICE_TYPE (parsed as by parse_device_type), then to the
/// first GPU, then the first device.
struct DeviceSelector {
  std::string name;
  std::optional<DeviceType> type;
};

namespace detail {
struct DeviceImpl;
}

/// An OpenCL device with its context, profiling-enabled queue and program
/// cache. Movable, not copyable. Thread-safe: renderers on several threads
/// may share one Device (OpenCL calls are thread-safe but for setting the
/// arguments of one kernel object, and each render makes its own; the
/// program cache is locked; making and destroying Devices is serialised);
/// it must outlive them, and must not be moved while in use.
class Device {
 public:
  explicit Device(const DeviceSelector& selector = {});
  ~Device();
  Device(Device&&) noexcept;
  Device& operator=(Device&&) noexcept;

  const DeviceInfo& info() const;
  std::string description() const;  ///< "platform / device"

  /// Device fission: `parts` sub-devices of this one with an equal share
  /// of its compute units each (CL_DEVICE_PARTITION_EQUALLY), each with its
  /// own context and queue, named "DEVICE (part k of parts)". They share
  /// the parent's memory (info().global_mem_bytes is the parent's). Throws
  /// DeviceError where the device cannot be split so (fewer compute units
  /// than parts, no partitioning). Sort-last rendering over several
  /// devices uses them on one CPU (include/clrender/sort_last.hpp).
  std::vector<Device> split(int parts) const;

  detail::DeviceImpl& impl() { return *impl_; }

 private:
  explicit Device(std::unique_ptr<detail::DeviceImpl> impl);
  std::unique_ptr<detail::DeviceImpl> impl_;
};

}  // namespace clrender
