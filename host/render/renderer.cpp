#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <functional>
#include <optional>
#include <tuple>

#include "cl/device_impl.hpp"
#include "cl/device_limits.hpp"
#include "render/empty_space.hpp"
#include "render/kernel_params.hpp"
#include "render/preintegration.hpp"

namespace clrender {
namespace detail {

// What a pre-integration table was built from; a table is rebuilt only when
// this changes. The scale-invariant table depends on the transfer function
// and n alone; the standard one also on the step (the paper's point).
struct TableKey {
  std::uint64_t tf_version = 0;
  Integral integral = Integral::ScaleInvariant;
  int n = 0, depth = 0;
  double step = 0.0, peak_width = 0.0, lo = 0.0, hi = 0.0;
  bool operator==(const TableKey& o) const {
    return std::tie(tf_version, integral, n, depth, step, peak_width, lo, hi) ==
           std::tie(o.tf_version, o.integral, o.n, o.depth, o.step, o.peak_width, o.lo, o.hi);
  }
};

struct RendererImpl {
  DeviceImpl* dev;
  std::optional<Volume> volume;
  std::optional<TransferFunction> tf;
  std::uint64_t tf_version = 0;
  cl::Buffer volume_buffer;
  cl::Buffer tf_buffer, iso_buffer, table_buffer, dummy_buffer;
  TableKey tf_key, iso_key, table_key, skip_key;  // what each buffer holds
  MacroGrid macro;                                // per volume
  cl::Buffer skip_buffer;                         // per transfer function and table sizes
  double empty_fraction = 0.0;                    // of the macro-cells, for skip_buffer
  int iso_count = 0;
  cl::Buffer image_buffer, count_buffer;
  std::size_t pixel_capacity = 0;
  RenderStats stats;

  explicit RendererImpl(DeviceImpl& d) : dev(&d) {
    const Float4 zero{};
    dummy_buffer = make_buffer(dev->context, &zero, sizeof(zero), "clCreateBuffer (dummy)");
  }

  TableKey key_for(const RenderSettings& s) const {
    TableKey k;
    k.tf_version = tf_version;
    k.integral = s.integral;
    k.n = s.table_size;
    k.depth = s.table_depth;
    const auto [lo, hi] = tf->domain_or(volume->value_min(), volume->value_max());
    k.lo = lo;
    k.hi = hi;
    if (s.integral == Integral::Standard) {
      k.step = step_world(*volume, s);
      k.peak_width = s.iso_peak_width;
    }
    return k;
  }

  // The 1D table and the isosurfaces depend on fewer inputs than the 2D/3D
  // tables: their keys leave the rest at zero.
  void ensure_tf_table(const std::function<const TransferFunction&()>& effective,
                       const RenderSettings& s, TableKey key) {
    key.n = s.tf_table_size;
    key.depth = 0;
    key.step = 0.0;
    if (tf_buffer() && tf_key == key) return;
    const std::vector<Float4> table = resample_transfer_function(effective(), s.tf_table_size);
    tf_buffer = make_buffer(dev->context, table.data(), table.size() * sizeof(Float4),
                            "clCreateBuffer (transfer function)");
    tf_key = key;
  }

  void ensure_isosurfaces(const RenderSettings& s, TableKey key) {
    key.n = key.depth = 0;
    key.step = key.peak_width = 0.0;
    if (iso_buffer() && iso_key == key) return;
    std::vector<Float4> block;
    if (s.integral == Integral::ScaleInvariant) block = isosurface_block(*tf, *volume);
    iso_count = int(block.size() / 2);
    iso_buffer = make_buffer(dev->context, block.data(), block.size() * sizeof(Float4),
                             "clCreateBuffer (isosurfaces)");
    iso_key = key;
  }

  // The empty macro-cells for the current transfer function; rebuilt only
  // when the transfer function, its domain or the table sizes change.
  void ensure_skip_flags(const std::function<const TransferFunction&()>& effective,
                         const RenderSettings& s, TableKey key) {
    if (!uses_empty_space_skipping(*volume, s)) return;
    key.n = s.table_size * 65536 + s.tf_table_size;
    key.depth = 0;
    key.step = 0.0;
    if (skip_buffer() && skip_key == key) return;
    std::vector<double> isos;
    if (s.integral == Integral::ScaleInvariant) {
      for (const Isosurface& iso : tf->isosurfaces()) {
        if (iso.opacity > 0.0) isos.push_back((iso.value - key.lo) / (key.hi - key.lo));
      }
    }
    const std::vector<std::uint8_t> flags =
        empty_cells(macro, effective(), isos, key.lo, 1.0 / (key.hi - key.lo), skip_margin(s));
    const std::vector<std::uint8_t> distances = empty_distances(macro.dims, flags);
    skip_buffer =
        make_buffer(dev->context, distances.data(), distances.size(), "clCreateBuffer (skip)");
    empty_fraction = double(std::count(flags.begin(), flags.end(), 1)) / double(flags.size());
    skip_key = key;
  }

  // Everything a render with `s` holds on the device at once, checked
  // against the device's limits before anything is allocated or enqueued.
  void check_memory(const RenderSettings& s) const {
    const std::size_t pixels = std::size_t(s.width) * std::size_t(s.height);
    std::vector<Allocation> buffers = {
        {"volume", volume->bytes().size()},
        {"transfer-function table", std::size_t(s.tf_table_size) * sizeof(Float4)},
        {"image", pixels * sizeof(Float4)},
        {"sample counts", pixels * sizeof(cl_uint)}};
    if (s.classification == Classification::Preintegrated) {
      const std::size_t n = std::size_t(s.table_size);
      buffers.push_back(
          s.integral == Integral::ScaleInvariant
              ? Allocation{"pre-integration table", si_table_entries(s.table_size) * sizeof(Float4)}
              : Allocation{"standard 3D pre-integration table",
                           n * n * std::size_t(s.table_depth) * sizeof(Float4)});
    }
    check_device_memory(dev->info, buffers);
  }

  // Builds the pre-integration table on the device; returns its kernel time.
  double build_table(const TransferFunction& effective, const RenderSettings& s,
                     const TableKey& key) {
    PreintegratedTable t =
        s.integral == Integral::ScaleInvariant
            ? build_scale_invariant_table(*dev, effective, s.table_size)
            : build_standard_table(*dev, effective, s.table_size, s.table_depth, key.step);
    table_buffer = t.buffer;
    table_key = key;
    return t.kernel_ms;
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
  if (volume.voxel_count() >= (std::size_t(1) << 31)) {
    // The kernels index voxels with 32-bit offsets.
    throw InputError("volume of " + std::to_string(volume.voxel_count()) +
                     " voxels is too large (at most 2^31 - 1)");
  }
  const std::size_t bytes = volume.bytes().size();
  detail::check_allocation(r.dev->info, bytes, "volume");
  r.volume_buffer =
      detail::make_buffer(r.dev->context, volume.bytes().data(), bytes, "clCreateBuffer (volume)");
  r.volume = volume;
  r.macro = detail::build_macro_grid(volume);
  r.skip_buffer = cl::Buffer();
}

void Renderer::set_transfer_function(const TransferFunction& tf) {
  impl_->tf = tf;
  ++impl_->tf_version;
}

const RenderStats& Renderer::last_stats() const { return impl_->stats; }

Image Renderer::render(const Camera& camera, const RenderSettings& settings) {
  auto& r = *impl_;
  if (!r.volume) throw Error("Renderer::render: no volume set");
  if (!r.tf) set_transfer_function(TransferFunction::default_for_volume());
  const detail::RenderParams params =
      detail::make_render_params(*r.volume, *r.tf, camera, settings);
  r.check_memory(settings);
  const detail::TableKey key = r.key_for(settings);
  const bool preintegrated = settings.classification == Classification::Preintegrated;
  std::optional<TransferFunction> effective;  // made only if a table is rebuilt
  const auto get_effective = [&]() -> const TransferFunction& {
    if (!effective) effective = detail::effective_transfer_function(*r.tf, *r.volume, settings);
    return *effective;
  };
  r.ensure_tf_table(get_effective, settings, key);
  r.ensure_isosurfaces(settings, key);
  r.ensure_skip_flags(get_effective, settings, key);
  r.stats.table_ms = 0.0;
  r.stats.table_rebuilt = false;
  if (preintegrated && !(r.table_buffer() && r.table_key == key)) {
    r.stats.table_ms = r.build_table(get_effective(), settings, key);
    r.stats.table_rebuilt = true;
  }
  const std::size_t pixels = std::size_t(settings.width) * settings.height;
  r.ensure_pixels(pixels);

  // The check costs about 15 % per segment on PoCL where nothing is empty
  // (measured on the Coulomb scene), so it is compiled in only when at least
  // a tenth of the macro-cells can be skipped.
  const bool skipping =
      detail::uses_empty_space_skipping(*r.volume, settings) && r.empty_fraction >= 0.1;
  const int lanes = detail::rays_per_item(settings, r.dev->info.type == DeviceType::CPU);
  const detail::Tile tile = detail::lane_tile(lanes);
  const cl::Program& program = r.dev->programs.get(
      "raymarch.cl", detail::raymarch_options(*r.volume, settings, skipping, lanes));
  cl::Kernel kernel =
      detail::cl_call("clCreateKernel (raymarch)", [&] { return cl::Kernel(program, "raymarch"); });
  const std::vector<detail::Float4> lights = detail::world_lights(camera, *r.volume, settings);
  cl::Buffer light_buffer =
      detail::make_buffer(r.dev->context, lights.data(), lights.size() * sizeof(detail::Float4),
                          "clCreateBuffer (lights)");
  cl::Event done;
  detail::cl_call("clEnqueueNDRangeKernel (raymarch)", [&] {
    kernel.setArg(0, sizeof(params), &params);
    kernel.setArg(1, r.volume_buffer);
    kernel.setArg(2, r.tf_buffer);
    kernel.setArg(3, preintegrated ? r.table_buffer : r.dummy_buffer);
    kernel.setArg(4, r.iso_buffer);
    kernel.setArg(5, r.iso_count);
    kernel.setArg(6, light_buffer);
    kernel.setArg(7, skipping ? r.skip_buffer : r.dummy_buffer);
    kernel.setArg(8, r.image_buffer);
    kernel.setArg(9, r.count_buffer);
    return r.dev->queue.enqueueNDRangeKernel(
        kernel, cl::NullRange,
        cl::NDRange(std::size_t((settings.width + tile.width - 1) / tile.width),
                    std::size_t((settings.height + tile.height - 1) / tile.height)),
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
  r.stats.kernel_ms = detail::event_ms(done);
  r.stats.samples = 0;
  for (cl_uint c : counts) r.stats.samples += c;
  return image;
}

}  // namespace clrender
