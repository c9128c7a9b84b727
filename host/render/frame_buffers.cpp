#include "render/frame_buffers.hpp"

#include <clrender/renderer.hpp>
#include <clrender/sort_last.hpp>
#include <cmath>
#include <cstring>

namespace clrender::detail {

void FrameBuffers::ensure(const FramePlan& plan) {
  if (plan.pixels > pixel_capacity_) {
    const std::size_t pixels = plan.pixels;
    image_ = cl_call("clCreateBuffer (image)", [&] {
      return cl::Buffer(dev_->context, CL_MEM_WRITE_ONLY, pixels * sizeof(Float4));
    });
    counts_ = cl_call("clCreateBuffer (sample counts)", [&] {
      return cl::Buffer(dev_->context, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_uint));
    });
    depth_ = cl_call("clCreateBuffer (depth)", [&] {
      return cl::Buffer(dev_->context, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_float));
    });
    values_ = cl::Buffer();  // made below when a blend mode needs it
    pixel_capacity_ = pixels;
  }
  if (plan.blend && !values_()) {
    values_ = cl_call("clCreateBuffer (values)", [&] {
      return cl::Buffer(dev_->context, CL_MEM_WRITE_ONLY, pixel_capacity_ * sizeof(cl_float));
    });
  }
  if (plan.march.bricked && plan.pixels > carry_capacity_) {
    carry_ = cl_call("clCreateBuffer (brick carry)", [&] {
      return cl::Buffer(dev_->context, CL_MEM_READ_WRITE, carry_bytes(plan.pixels));
    });
    carry_capacity_ = plan.pixels;
  }
}

void FrameBuffers::fill_start(std::size_t pixels, bool blend) {
  struct alignas(16) Start {
    Float4 state[kCarryPerPixel];
  };
  static_assert(sizeof(Start) == RayStates::kFloats * sizeof(float));
  Start start;
  const RayStates fresh = fresh_ray_states(1, {0, 0, 1, 1, {}});
  std::memcpy(&start, fresh.data.data(), sizeof(start));
  cl::CommandQueue& queue = dev_->queue;
  cl_call("clEnqueueFillBuffer (brick state)",
          [&] { return queue.enqueueFillBuffer(carry_, start, 0, pixels * sizeof(Start)); });
  cl_call("clEnqueueFillBuffer (image)",
          [&] { return queue.enqueueFillBuffer(image_, Float4{}, 0, pixels * sizeof(Float4)); });
  cl_call("clEnqueueFillBuffer (depth)", [&] {
    return queue.enqueueFillBuffer(depth_, cl_float(INFINITY), 0, pixels * sizeof(cl_float));
  });
  cl_call("clEnqueueFillBuffer (sample counts)", [&] {
    return queue.enqueueFillBuffer(counts_, cl_uint(0), 0, pixels * sizeof(cl_uint));
  });
  if (blend) {
    cl_call("clEnqueueFillBuffer (values)", [&] {
      return queue.enqueueFillBuffer(values_, cl_float(NAN), 0, pixels * sizeof(cl_float));
    });
  }
}

}  // namespace clrender::detail
