#include <clrender/error.hpp>
#include <clrender/renderer.hpp>

#include <optional>

#include "cl/device_impl.hpp"
#include "render/kernel_params.hpp"

namespace clrender {
namespace detail {

struct RendererImpl {
  DeviceImpl* dev;
  std::optional<Volume> volume;
  std::optional<TransferFunction> tf;
  cl::Buffer volume_buffer;
  cl::Buffer tf_buffer;
  int tf_buffer_size = 0;  // entries in tf_buffer; 0 when stale
  cl::Buffer image_buffer, count_buffer;
  std::size_t pixel_capacity = 0;
  RenderStats stats;

  explicit RendererImpl(DeviceImpl& d) : dev(&d) {}

  void ensure_tf_table(int n) {
    if (tf_buffer_size == n) return;
    const std::vector<Float4> table = resample_transfer_function(*tf, n);
    tf_buffer = cl_call("clCreateBuffer (transfer function)", [&] {
      return cl::Buffer(dev->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                        table.size() * sizeof(Float4), const_cast<Float4*>(table.data()));
    });
    tf_buffer_size = n;
  }

  void ensure_pixels(std::size_t pixels) {
    if (pixels <= pixel_capacity) return;
    image_buffer = cl_call("clCreateBuffer (image)", [&] {
      return cl::Buffer(dev->context, CL_MEM_WRITE_ONLY, pixels * sizeof(Float4));
    });
    count_buffer = cl_call("clCreateBuffer (sample counts)", [&] {
      return cl::Buffer(dev->context, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_uint));
    });
    pixel_capacity = pixels;
  }
};

}  // namespace detail

Renderer::Renderer(Device& device) : impl_(std::make_unique<detail::RendererImpl>(device.impl())) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::set_volume(const Volume& volume) {
  auto& r = *impl_;
  const std::size_t bytes = volume.bytes().size();
  if (volume.voxel_count() >= (std::size_t(1) << 31)) {
    // The kernels index voxels with 32-bit offsets.
    throw InputError("volume of " + std::to_string(volume.voxel_count()) +
                     " voxels is too large (at most 2^31 - 1)");
  }
  if (bytes > r.dev->info.max_alloc_bytes) {
    throw DeviceError("volume of " + std::to_string(bytes) + " bytes exceeds the device's "
                      "largest allocation (" + std::to_string(r.dev->info.max_alloc_bytes) +
                      " bytes, CL_DEVICE_MAX_MEM_ALLOC_SIZE)",
                      CL_INVALID_BUFFER_SIZE);
  }
  r.volume_buffer = detail::cl_call("clCreateBuffer (volume)", [&] {
    return cl::Buffer(r.dev->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes,
                      const_cast<std::byte*>(volume.bytes().data()));
  });
  r.volume = volume;
}

void Renderer::set_transfer_function(const TransferFunction& tf) {
  impl_->tf = tf;
  impl_->tf_buffer_size = 0;
}

const RenderStats& Renderer::last_stats() const { return impl_->stats; }

Image Renderer::render(const Camera& camera, const RenderSettings& settings) {
  auto& r = *impl_;
  if (!r.volume) throw Error("Renderer::render: no volume set");
  if (!r.tf) r.tf = TransferFunction::default_for_volume();
  const detail::RenderParams params = detail::make_render_params(*r.volume, *r.tf, camera, settings);
  r.ensure_tf_table(settings.tf_table_size);
  const std::size_t pixels = std::size_t(settings.width) * settings.height;
  r.ensure_pixels(pixels);

  const cl::Program& program =
      r.dev->programs.get("raymarch.cl", detail::raymarch_options(*r.volume, settings));
  cl::Kernel kernel = detail::cl_call("clCreateKernel (raymarch)",
                                      [&] { return cl::Kernel(program, "raymarch"); });
  cl::Event done;
  detail::cl_call("clEnqueueNDRangeKernel (raymarch)", [&] {
    kernel.setArg(0, sizeof(params), &params);
    kernel.setArg(1, r.volume_buffer);
    kernel.setArg(2, r.tf_buffer);
    kernel.setArg(3, r.image_buffer);
    kernel.setArg(4, r.count_buffer);
    return r.dev->queue.enqueueNDRangeKernel(
        kernel, cl::NullRange, cl::NDRange(std::size_t(settings.width), std::size_t(settings.height)),
        cl::NullRange, nullptr, &done);
  });
  Image image(settings.width, settings.height);
  std::vector<cl_uint> counts(pixels);
  detail::cl_call("clEnqueueReadBuffer (image)", [&] {
    r.dev->queue.enqueueReadBuffer(r.image_buffer, CL_TRUE, 0, pixels * sizeof(detail::Float4),
                                   image.rgba.data());
    return r.dev->queue.enqueueReadBuffer(r.count_buffer, CL_TRUE, 0, pixels * sizeof(cl_uint),
                                          counts.data());
  });
  const cl_ulong start = done.getProfilingInfo<CL_PROFILING_COMMAND_START>();
  const cl_ulong end = done.getProfilingInfo<CL_PROFILING_COMMAND_END>();
  r.stats.kernel_ms = double(end - start) * 1e-6;
  r.stats.samples = 0;
  for (cl_uint c : counts) r.stats.samples += c;
  return image;
}

}  // namespace clrender
