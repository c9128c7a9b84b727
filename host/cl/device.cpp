#include <algorithm>
#include <cctype>
#include <clrender/device.hpp>
#include <clrender/error.hpp>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <sstream>

#include "cl/device_impl.hpp"

namespace clrender {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

DeviceType type_of(cl_device_type t) {
  if (t & CL_DEVICE_TYPE_GPU) return DeviceType::GPU;
  if (t & CL_DEVICE_TYPE_CPU) return DeviceType::CPU;
  if (t & CL_DEVICE_TYPE_ACCELERATOR) return DeviceType::Accelerator;
  return DeviceType::Other;
}

struct DeviceTypeName {
  DeviceType type;
  const char* name;
};
constexpr DeviceTypeName kDeviceTypeNames[] = {{DeviceType::CPU, "cpu"},
                                               {DeviceType::GPU, "gpu"},
                                               {DeviceType::Accelerator, "accelerator"},
                                               {DeviceType::Other, "other"}};

// The OpenCL ICD loader and PoCL initialise themselves on the first
// platform query, and two threads doing that at once crashed (two Devices
// made concurrently, tests/render/test_concurrency.cpp). Enumerating and
// creating contexts is rare and cheap next to rendering, so it is serialised.
std::mutex& platform_mutex() {
  static std::mutex m;
  return m;
}

struct Found {
  DeviceInfo info;
  cl::Device device;
};

std::vector<Found> enumerate() {
  const std::lock_guard<std::mutex> lock(platform_mutex());
  std::vector<Found> out;
  std::vector<cl::Platform> platforms;
  // The ICD loader reports "no platform" as an error; that is an empty list.
  cl_uint count = 0;
  if (clGetPlatformIDs(0, nullptr, &count) != CL_SUCCESS || count == 0) return out;
  detail::cl_call("clGetPlatformIDs", [&] { return cl::Platform::get(&platforms); });
  for (std::size_t p = 0; p < platforms.size(); ++p) {
    std::vector<cl::Device> devices;
    try {
      platforms[p].getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;  // a platform without devices
    }
    for (std::size_t d = 0; d < devices.size(); ++d) {
      const cl::Device& dev = devices[d];
      DeviceInfo i;
      i.platform_index = int(p);
      i.device_index = int(d);
      i.platform_name = platforms[p].getInfo<CL_PLATFORM_NAME>();
      i.device_name = dev.getInfo<CL_DEVICE_NAME>();
      i.type = type_of(dev.getInfo<CL_DEVICE_TYPE>());
      i.version = dev.getInfo<CL_DEVICE_VERSION>();
      i.global_mem_bytes = dev.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
      i.max_alloc_bytes = dev.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
      i.compute_units = dev.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
      out.push_back({i, dev});
    }
  }
  return out;
}

std::string env_or(const std::string& value, const char* var) {
  if (!value.empty()) return value;
  const char* e = std::getenv(var);
  return e ? std::string(e) : std::string();
}

std::string describe(const DeviceInfo& i) { return i.platform_name + " / " + i.device_name; }

}  // namespace

const char* to_string(DeviceType type) {
  for (const DeviceTypeName& d : kDeviceTypeNames) {
    if (d.type == type) return d.name;
  }
  return "other";
}

DeviceType parse_device_type(const std::string& text, const std::string& what) {
  const std::string t = lower(text);
  for (const DeviceTypeName& d : kDeviceTypeNames) {
    if (t == d.name) return d.type;
  }
  throw InputError(what + ": device type '" + text +
                   "' is not one of cpu, gpu, accelerator, other");
}

std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> out;
  for (const Found& f : enumerate()) out.push_back(f.info);
  return out;
}

namespace detail {
DeviceImpl::DeviceImpl(const DeviceInfo& i, cl::Device d)
    : info(i),
      device(d),
      context(cl_call("clCreateContext", [&] { return cl::Context(d); })),
      queue(cl_call("clCreateCommandQueue",
                    [&] { return cl::CommandQueue(context, d, CL_QUEUE_PROFILING_ENABLE); })),
      programs(context, device) {}
}  // namespace detail

Device::Device(const DeviceSelector& selector) {
  const std::string name = lower(env_or(selector.name, "CLRENDER_DEVICE"));
  std::optional<DeviceType> type = selector.type;
  if (!type) {
    const std::string env = env_or("", "CLRENDER_DEVICE_TYPE");
    if (!env.empty()) type = parse_device_type(env, "CLRENDER_DEVICE_TYPE");
  }
  const std::vector<Found> all = enumerate();
  if (all.empty()) {
    throw DeviceError(
        "no OpenCL platform found. Hint: install an OpenCL driver (e.g. apt-get install "
        "pocl-opencl-icd) and check with `clrender --list-devices`",
        -1001);
  }
  const Found* chosen = nullptr;
  for (const Found& f : all) {
    if (type && f.info.type != *type) continue;
    if (!name.empty() && lower(describe(f.info)).find(name) == std::string::npos) continue;
    if (!chosen || (name.empty() && !type && f.info.type == DeviceType::GPU &&
                    chosen->info.type != DeviceType::GPU)) {
      chosen = &f;
    }
  }
  if (!chosen) {
    std::ostringstream m;
    m << "no OpenCL device matches";
    if (!name.empty()) m << " name '" << name << "'";
    if (type) m << " type '" << to_string(*type) << "'";
    m << "; available:";
    for (const Found& f : all) {
      m << " [" << describe(f.info) << " (" << to_string(f.info.type) << ")]";
    }
    throw DeviceError(m.str(), CL_DEVICE_NOT_FOUND);
  }
  const std::lock_guard<std::mutex> lock(platform_mutex());
  impl_ = std::make_unique<detail::DeviceImpl>(chosen->info, chosen->device);
}

Device::~Device() {
  if (!impl_) return;  // moved from
  const std::lock_guard<std::mutex> lock(platform_mutex());
  impl_.reset();
}
Device::Device(Device&&) noexcept = default;
Device& Device::operator=(Device&&) noexcept = default;

Device::Device(std::unique_ptr<detail::DeviceImpl> impl) : impl_(std::move(impl)) {}

std::vector<Device> Device::split(int parts) const {
  const unsigned units = impl_->info.compute_units;
  if (parts < 1 || unsigned(parts) > units) {
    throw DeviceError(description() + ": cannot split " + std::to_string(units) +
                          " compute units into " + std::to_string(parts) + " sub-devices",
                      CL_INVALID_VALUE);
  }
  const cl_device_partition_property props[] = {
      CL_DEVICE_PARTITION_EQUALLY, cl_device_partition_property(units / unsigned(parts)), 0};
  std::vector<cl::Device> subs;
  cl_int err = CL_SUCCESS;
  try {
    err = impl_->device.createSubDevices(props, &subs);
  } catch (const cl::Error& e) {
    err = e.err();
  }
  if (err != CL_SUCCESS || subs.size() < std::size_t(parts)) {
    throw DeviceError(description() + ": device fission into " + std::to_string(parts) +
                          " sub-devices failed (clCreateSubDevices)",
                      err != CL_SUCCESS ? err : CL_INVALID_VALUE);
  }
  std::vector<Device> out;
  const std::lock_guard<std::mutex> lock(platform_mutex());
  for (int k = 0; k < parts; ++k) {
    DeviceInfo info = impl_->info;
    info.compute_units = units / unsigned(parts);
    info.device_name += " (part " + std::to_string(k + 1) + " of " + std::to_string(parts) + ")";
    out.push_back(Device(std::make_unique<detail::DeviceImpl>(info, subs[std::size_t(k)])));
  }
  return out;
}

const DeviceInfo& Device::info() const { return impl_->info; }
std::string Device::description() const { return describe(impl_->info); }

}  // namespace clrender
