#pragma once
// The one place that includes the Khronos C++ bindings.
#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#define CL_HPP_ENABLE_EXCEPTIONS
#include <CL/opencl.hpp>
#include <string>

namespace clrender::detail {

/// Symbolic name of an OpenCL error code ("CL_OUT_OF_RESOURCES").
const char* cl_error_name(int code);

/// Throws DeviceError: "<call> failed: CL_NAME (code). Hint: ...".
[[noreturn]] void throw_cl_error(const std::string& call, int code);

/// Runs `f`, translating cl::Error into DeviceError naming `call`.
template <typename F>
auto cl_call(const char* call, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const cl::Error& e) {
    throw_cl_error(std::string(call) + " (" + e.what() + ")", e.err());
  }
}

}  // namespace clrender::detail
