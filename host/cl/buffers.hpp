#pragma once
// Small helpers of the OpenCL layer: a buffer holding a copy of host data,
// and a profiled event's kernel time.
#include <cstddef>

#include "cl/cl_bindings.hpp"

namespace clrender::detail {

/// A read-only buffer holding a copy of `data`; an empty one still gets 16
/// bytes, since OpenCL has no empty buffers. `what` names the call in errors.
cl::Buffer make_buffer(cl::Context& ctx, const void* data, std::size_t bytes, const char* what);

/// Kernel time of a profiled event, in milliseconds.
double event_ms(const cl::Event& e);

}  // namespace clrender::detail
