#pragma once
#include <clrender/device.hpp>

#include "cl/cl_bindings.hpp"
#include "cl/program_cache.hpp"

namespace clrender::detail {

struct DeviceImpl {
  DeviceInfo info;
  cl::Device device;
  cl::Context context;
  cl::CommandQueue queue;  // in-order, profiling enabled
  ProgramCache programs;

  DeviceImpl(const DeviceInfo& i, cl::Device d);
};

}  // namespace clrender::detail
