#include <clrender/error.hpp>

#include "cl/cl_bindings.hpp"

namespace clrender::detail {

const char* cl_error_name(int code) {
  switch (code) {
#define CLR_CASE(x) \
  case x:           \
    return #x;
    CLR_CASE(CL_SUCCESS)
    CLR_CASE(CL_DEVICE_NOT_FOUND)
    CLR_CASE(CL_DEVICE_NOT_AVAILABLE)
    CLR_CASE(CL_COMPILER_NOT_AVAILABLE)
    CLR_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    CLR_CASE(CL_OUT_OF_RESOURCES)
    CLR_CASE(CL_OUT_OF_HOST_MEMORY)
    CLR_CASE(CL_PROFILING_INFO_NOT_AVAILABLE)
    CLR_CASE(CL_MEM_COPY_OVERLAP)
    CLR_CASE(CL_IMAGE_FORMAT_MISMATCH)
    CLR_CASE(CL_IMAGE_FORMAT_NOT_SUPPORTED)
    CLR_CASE(CL_BUILD_PROGRAM_FAILURE)
    CLR_CASE(CL_MAP_FAILURE)
    CLR_CASE(CL_MISALIGNED_SUB_BUFFER_OFFSET)
    CLR_CASE(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    CLR_CASE(CL_COMPILE_PROGRAM_FAILURE)
    CLR_CASE(CL_LINKER_NOT_AVAILABLE)
    CLR_CASE(CL_LINK_PROGRAM_FAILURE)
    CLR_CASE(CL_DEVICE_PARTITION_FAILED)
    CLR_CASE(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
    CLR_CASE(CL_INVALID_VALUE)
    CLR_CASE(CL_INVALID_DEVICE_TYPE)
    CLR_CASE(CL_INVALID_PLATFORM)
    CLR_CASE(CL_INVALID_DEVICE)
    CLR_CASE(CL_INVALID_CONTEXT)
    CLR_CASE(CL_INVALID_QUEUE_PROPERTIES)
    CLR_CASE(CL_INVALID_COMMAND_QUEUE)
    CLR_CASE(CL_INVALID_HOST_PTR)
    CLR_CASE(CL_INVALID_MEM_OBJECT)
    CLR_CASE(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
    CLR_CASE(CL_INVALID_IMAGE_SIZE)
    CLR_CASE(CL_INVALID_SAMPLER)
    CLR_CASE(CL_INVALID_BINARY)
    CLR_CASE(CL_INVALID_BUILD_OPTIONS)
    CLR_CASE(CL_INVALID_PROGRAM)
    CLR_CASE(CL_INVALID_PROGRAM_EXECUTABLE)
    CLR_CASE(CL_INVALID_KERNEL_NAME)
    CLR_CASE(CL_INVALID_KERNEL_DEFINITION)
    CLR_CASE(CL_INVALID_KERNEL)
    CLR_CASE(CL_INVALID_ARG_INDEX)
    CLR_CASE(CL_INVALID_ARG_VALUE)
    CLR_CASE(CL_INVALID_ARG_SIZE)
    CLR_CASE(CL_INVALID_KERNEL_ARGS)
    CLR_CASE(CL_INVALID_WORK_DIMENSION)
    CLR_CASE(CL_INVALID_WORK_GROUP_SIZE)
    CLR_CASE(CL_INVALID_WORK_ITEM_SIZE)
    CLR_CASE(CL_INVALID_GLOBAL_OFFSET)
    CLR_CASE(CL_INVALID_EVENT_WAIT_LIST)
    CLR_CASE(CL_INVALID_EVENT)
    CLR_CASE(CL_INVALID_OPERATION)
    CLR_CASE(CL_INVALID_GL_OBJECT)
    CLR_CASE(CL_INVALID_BUFFER_SIZE)
    CLR_CASE(CL_INVALID_MIP_LEVEL)
    CLR_CASE(CL_INVALID_GLOBAL_WORK_SIZE)
    CLR_CASE(CL_INVALID_PROPERTY)
    CLR_CASE(CL_INVALID_IMAGE_DESCRIPTOR)
    CLR_CASE(CL_INVALID_COMPILER_OPTIONS)
    CLR_CASE(CL_INVALID_LINKER_OPTIONS)
    CLR_CASE(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef CLR_CASE
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
    default:
      return "CL_UNKNOWN_ERROR";
  }
}

namespace {
const char* hint_for(int code) {
  switch (code) {
    case -1001:
    case CL_DEVICE_NOT_FOUND:
      return "no OpenCL platform/device found; install an ICD (e.g. apt-get install "
             "pocl-opencl-icd) and check `clrender --list-devices`";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE:
    case CL_OUT_OF_RESOURCES:
    case CL_OUT_OF_HOST_MEMORY:
    case CL_INVALID_BUFFER_SIZE:
      return "the device ran out of memory; use a smaller volume, image or table";
    case CL_BUILD_PROGRAM_FAILURE:
      return "a kernel failed to compile; see the build log";
    case CL_INVALID_WORK_GROUP_SIZE:
      return "the work-group size does not suit this device";
    case CL_PROFILING_INFO_NOT_AVAILABLE:
      return "the queue was created without profiling";
    default:
      return "see the OpenCL specification for this error code";
  }
}
}  // namespace

void throw_cl_error(const std::string& call, int code) {
  throw DeviceError(call + " failed: " + cl_error_name(code) + " (" + std::to_string(code) +
                        "). Hint: " + hint_for(code),
                    code);
}

}  // namespace clrender::detail
