#pragma once
// The frame's device buffers (the renderer's third resource): the image,
// sample counts, depth, the blend modes' values and the rays' state carried
// between brick passes. Grown to the largest frame seen, never shrunk.
#include <cstddef>

#include "cl/device_impl.hpp"
#include "render/frame_plan.hpp"

namespace clrender::detail {

class FrameBuffers {
 public:
  explicit FrameBuffers(DeviceImpl& dev) : dev_(&dev) {}

  /// Buffers for a frame of `plan`: its pixels, the values of a blend mode,
  /// the carry of a bricked one.
  void ensure(const FramePlan& plan);

  /// A bricked frame's start over `pixels` pixels: every ray's fresh state
  /// in the carry (fresh_ray_states), and the outputs of a ray that meets no
  /// brick (`blend`: the values too).
  void fill_start(std::size_t pixels, bool blend);

  const cl::Buffer& image() const { return image_; }
  const cl::Buffer& counts() const { return counts_; }
  const cl::Buffer& depth() const { return depth_; }
  const cl::Buffer& values() const { return values_; }
  const cl::Buffer& carry() const { return carry_; }

 private:
  DeviceImpl* dev_;
  cl::Buffer image_, counts_, depth_, values_;
  std::size_t pixel_capacity_ = 0;  // of image_, counts_, depth_ and values_
  cl::Buffer carry_;
  std::size_t carry_capacity_ = 0;
};

}  // namespace clrender::detail
