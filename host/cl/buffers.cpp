#include "cl/buffers.hpp"

namespace clrender::detail {

double event_ms(const cl::Event& e) {
  const cl_ulong start = e.getProfilingInfo<CL_PROFILING_COMMAND_START>();
  const cl_ulong end = e.getProfilingInfo<CL_PROFILING_COMMAND_END>();
  return double(end - start) * 1e-6;
}

cl::Buffer make_buffer(cl::Context& ctx, const void* data, std::size_t bytes, const char* what) {
  alignas(16) static const unsigned char zero[16] = {};
  if (bytes == 0) {
    data = zero;
    bytes = sizeof(zero);
  }
  return cl_call(what, [&] {
    return cl::Buffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes, const_cast<void*>(data));
  });
}

}  // namespace clrender::detail
