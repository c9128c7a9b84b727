#include <algorithm>
#include <cmath>
#include <cstdint>
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <functional>
#include <optional>
#include <tuple>

#include "cl/device_impl.hpp"
#include "cl/device_limits.hpp"
#include "cl/kernel_args.hpp"
#include "render/bricks.hpp"
#include "render/empty_space.hpp"
#include "render/kernel_params.hpp"
#include "render/preintegration.hpp"

namespace clrender {
namespace {
// The alignment at which a CPU device uses the volume's own memory
// (CL_MEM_USE_HOST_PTR): a page, which also meets every device's
// CL_DEVICE_MEM_BASE_ADDR_ALIGN.
constexpr std::uintptr_t kVoxelAlignment = 4096;
// Float4s of the rays' state per pixel between brick passes (raymarch.cl).
constexpr std::size_t kCarryPerPixel = 4;
}  // namespace

namespace detail {

// One key type per cached device resource: each holds every input its
// resource is built from and nothing else, so a rebuild happens exactly when
// one of them changes (an input forgotten in a key would serve a stale
// buffer; a field in the wrong key, a needless rebuild). The transfer
// function enters as its version number (Renderer::set_transfer_function).

// The domain [lo, hi] the transfer function maps onto, in data units.
struct Domain {
  double lo = 0.0, hi = 0.0;
  auto tie() const { return std::tie(lo, hi); }
};

// The transfer function the kernels see (effective_transfer_function):
// under the standard integral its isosurfaces become peaks of this width.
struct EffectiveTfKey {
  std::uint64_t tf_version = 0;
  Integral integral = Integral::ScaleInvariant;
  double peak_width = 0.0;  // standard only
  Domain domain;
  auto tie() const {
    return std::tuple_cat(std::tie(tf_version, integral, peak_width), domain.tie());
  }
};

// The 1D table of post-classification.
struct TfTableKey {
  EffectiveTfKey tf;
  int entries = 0;
  auto tie() const { return std::tuple_cat(tf.tie(), std::tie(entries)); }
};

// The isosurface block (scale-invariant only; normalised to the domain).
struct IsosurfaceKey {
  std::uint64_t tf_version = 0;
  Integral integral = Integral::ScaleInvariant;
  Domain domain;
  auto tie() const { return std::tuple_cat(std::tie(tf_version, integral), domain.tie()); }
};

// The pre-integration table: the scale-invariant one depends on the
// transfer function and n alone; the standard one also on the step and its
// depth (the paper's point).
struct PreintegrationKey {
  EffectiveTfKey tf;
  int n = 0;
  int depth = 0;      // standard only
  double step = 0.0;  // standard only
  auto tie() const { return std::tuple_cat(tf.tie(), std::tie(n, depth, step)); }
};

// The empty macro-cells: the transfer function, and the margins of both
// tables' interpolation (skip_margin). Per volume (reset by set_volume).
struct SkipKey {
  EffectiveTfKey tf;
  int table_size = 0, tf_table_size = 0;
  auto tie() const { return std::tuple_cat(tf.tie(), std::tie(table_size, tf_table_size)); }
};

// A device resource and the key it was built from.
template <typename Key>
struct Cached {
  std::optional<Key> key;
  cl::Buffer buffer;
  bool holds(const Key& k) const { return key && buffer() && key->tie() == k.tie(); }
  void store(const Key& k, cl::Buffer b) {
    key = k;
    buffer = std::move(b);
  }
  void clear() { *this = Cached(); }
};

struct RendererImpl {
  DeviceImpl* dev;
  std::optional<Volume> volume;
  std::optional<TransferFunction> tf;
  std::uint64_t tf_version = 0;
  cl::Buffer volume_buffer, dummy_buffer;  // the whole volume (made by ensure_volume)
  // Bricks (RenderTuning::bricks), made by ensure_bricks; per volume.
  glm::ivec3 brick_grid{0};
  int brick_ghost = 0;
  std::vector<Brick> bricks;
  std::vector<cl::Buffer> brick_buffers;
  cl::Buffer carry_buffer;  // the rays' state between brick passes
  std::size_t carry_capacity = 0;
  Cached<TfTableKey> tf_table;
  Cached<IsosurfaceKey> isosurfaces;
  int iso_count = 0;  // of `isosurfaces`
  Cached<PreintegrationKey> table;
  MacroGrid macro;              // per volume
  Cached<SkipKey> skip;         // per volume
  cl::Buffer cell_ranges;       // per volume: (lo, hi) per macro-cell, blend max and min
  double empty_fraction = 0.0;  // of the macro-cells, for `skip`
  cl::Buffer image_buffer, count_buffer, depth_buffer, value_buffer;
  std::size_t pixel_capacity = 0;
  RenderStats stats;

  explicit RendererImpl(DeviceImpl& d) : dev(&d) {
    const Float4 zero{};
    dummy_buffer = make_buffer(dev->context, &zero, sizeof(zero), "clCreateBuffer (dummy)");
  }

  Domain domain() const {
    const auto [lo, hi] = tf->domain_or(volume->value_min(), volume->value_max());
    return {lo, hi};
  }

  EffectiveTfKey effective_key(const RenderSettings& s) const {
    EffectiveTfKey k;
    k.tf_version = tf_version;
    k.integral = s.integral;
    // Peaks only where they are made (effective_transfer_function).
    if (s.integral == Integral::Standard && s.blend == Blend::Composite) {
      k.peak_width = s.iso_peak_width;
    }
    k.domain = domain();
    return k;
  }

  void ensure_tf_table(const std::function<const TransferFunction&()>& effective,
                       const RenderSettings& s, const RenderTuning& t) {
    const TfTableKey key{effective_key(s), t.tf_table_size};
    if (tf_table.holds(key)) return;
    const std::vector<Float4> entries = resample_transfer_function(effective(), t.tf_table_size);
    tf_table.store(key, make_buffer(dev->context, entries.data(), entries.size() * sizeof(Float4),
                                    "clCreateBuffer (transfer function)"));
  }

  void ensure_isosurfaces(const RenderSettings& s) {
    const IsosurfaceKey key{tf_version, s.integral, domain()};
    if (isosurfaces.holds(key)) return;
    std::vector<Float4> block;
    if (s.integral == Integral::ScaleInvariant) block = isosurface_block(*tf, *volume);
    iso_count = int(block.size() / 2);
    isosurfaces.store(key, make_buffer(dev->context, block.data(), block.size() * sizeof(Float4),
                                       "clCreateBuffer (isosurfaces)"));
  }

  // The empty macro-cells for the current transfer function.
  void ensure_skip_flags(const std::function<const TransferFunction&()>& effective,
                         const RenderSettings& s, const RenderTuning& t) {
    if (!uses_empty_space_skipping(*volume, s, t) || s.blend != Blend::Composite) return;
    const SkipKey key{effective_key(s), s.table_size, t.tf_table_size};
    if (skip.holds(key)) return;
    const Domain d = key.tf.domain;
    std::vector<double> isos;
    if (s.integral == Integral::ScaleInvariant) {
      for (const Isosurface& iso : tf->isosurfaces()) {
        if (iso.opacity > 0.0) isos.push_back((iso.value - d.lo) / (d.hi - d.lo));
      }
    }
    const std::vector<std::uint8_t> flags =
        empty_cells(macro, effective(), isos, d.lo, 1.0 / (d.hi - d.lo), skip_margin(s, t));
    const std::vector<std::uint8_t> distances = empty_distances(macro.dims, flags);
    skip.store(key, make_buffer(dev->context, distances.data(), distances.size(),
                                "clCreateBuffer (skip)"));
    empty_fraction = double(std::count(flags.begin(), flags.end(), 1)) / double(flags.size());
  }

  PreintegrationKey table_key(const RenderSettings& s) const {
    PreintegrationKey k;
    k.tf = effective_key(s);
    k.n = s.table_size;
    if (s.integral == Integral::Standard) {
      k.depth = s.table_depth;
      k.step = step_world(*volume, s);
    }
    return k;
  }

  // Everything a render with `s` holds on the device at once, checked
  // against the device's limits before anything is allocated or enqueued.
  // `buffers`: the volume's, or its bricks' and their carried state.
  void check_memory(const RenderSettings& s, const RenderTuning& t,
                    std::vector<Allocation> buffers) const {
    const std::size_t pixels = std::size_t(s.width) * std::size_t(s.height);
    buffers.insert(buffers.end(), {
        {"transfer-function table", std::size_t(t.tf_table_size) * sizeof(Float4)},
        {"image", pixels * sizeof(Float4)},
        {"depth", pixels * sizeof(cl_float)},
        {"sample counts", pixels * sizeof(cl_uint)}});
    if (s.blend != Blend::Composite) buffers.push_back({"values", pixels * sizeof(cl_float)});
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
                     const PreintegrationKey& key) {
    PreintegratedTable t =
        s.integral == Integral::ScaleInvariant
            ? build_scale_invariant_table(*dev, effective, s.table_size)
            : build_standard_table(*dev, effective, s.table_size, s.table_depth, key.step);
    table.store(key, t.buffer);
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
    depth_buffer = cl_call("clCreateBuffer (depth)", [&] {
      return cl::Buffer(dev->context, CL_MEM_WRITE_ONLY, pixels * sizeof(cl_float));
    });
    value_buffer = cl::Buffer();  // made by ensure_values when a blend mode needs it
    pixel_capacity = pixels;
  }

  // The whole volume on the device. A CPU device reads page-aligned voxels
  // where they are (the readers of uncompressed files put them there,
  // io::allocate_voxels): no second copy of the volume in host memory. The
  // Volume kept in `volume` keeps them alive, and nothing writes them.
  // Elsewhere the device gets a copy.
  void ensure_volume() {
    if (volume_buffer()) return;
    const std::size_t bytes = volume->bytes().size();
    check_allocation(dev->info, bytes, "volume");
    const std::byte* voxels = volume->bytes().data();
    const bool in_place = dev->info.type == DeviceType::CPU &&
                          reinterpret_cast<std::uintptr_t>(voxels) % kVoxelAlignment == 0;
    if (in_place) {
      volume_buffer = cl_call("clCreateBuffer (volume)", [&] {
        return cl::Buffer(dev->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes,
                          const_cast<std::byte*>(voxels));
      });
    } else {
      volume_buffer = make_buffer(dev->context, voxels, bytes, "clCreateBuffer (volume)");
    }
  }

  // One brick on the device: on a CPU, a slab of page-aligned voxels is
  // used in place (as ensure_volume does with the whole volume); anything
  // else is copied from the volume's voxels by rectangle.
  cl::Buffer upload_brick(const Brick& b) {
    const std::size_t es = voxel_size(volume->type());
    const glm::ivec3 n = volume->dims();
    const std::size_t bytes = brick_bytes(b, volume->type());
    check_allocation(dev->info, bytes, "volume brick");
    if (dev->info.type == DeviceType::CPU && is_slab(b, n)) {
      const std::byte* start =
          volume->bytes().data() + std::size_t(b.origin.z) * std::size_t(n.x) * n.y * es;
      if (reinterpret_cast<std::uintptr_t>(start) % kVoxelAlignment == 0) {
        return cl_call("clCreateBuffer (brick)", [&] {
          return cl::Buffer(dev->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes,
                            const_cast<std::byte*>(start));
        });
      }
    }
    cl::Buffer buffer = cl_call("clCreateBuffer (brick)", [&] {
      return cl::Buffer(dev->context, CL_MEM_READ_ONLY, bytes);
    });
    cl_call("clEnqueueWriteBufferRect (brick)", [&] {
      return dev->queue.enqueueWriteBufferRect(
          buffer, CL_TRUE, {0, 0, 0},
          {std::size_t(b.origin.x) * es, std::size_t(b.origin.y), std::size_t(b.origin.z)},
          {std::size_t(b.dims.x) * es, std::size_t(b.dims.y), std::size_t(b.dims.z)},
          std::size_t(b.dims.x) * es, std::size_t(b.dims.x) * es * b.dims.y,
          std::size_t(n.x) * es, std::size_t(n.x) * es * n.y, volume->bytes().data());
    });
    return buffer;
  }

  // The bricks of `grid` with `ghost` voxels of ghost layer, each its own
  // buffer, kept while the grid and ghost stay.
  void ensure_bricks(glm::ivec3 grid, int ghost) {
    if (brick_grid == grid && brick_ghost == ghost && !brick_buffers.empty()) return;
    release_bricks();
    bricks = split_bricks(volume->dims(), grid, ghost);
    for (const Brick& b : bricks) brick_buffers.push_back(upload_brick(b));
    brick_grid = grid;
    brick_ghost = ghost;
  }

  void release_bricks() {
    brick_buffers.clear();
    brick_grid = glm::ivec3(0);
  }

  // The state a ray starts with (raymarch.cl's, per pixel: acc 0, crossing
  // 0, value 0, depth +inf, count 0) and a miss's outputs.
  void fill_brick_start(std::size_t pixels, bool blend) {
    struct alignas(16) Start {
      Float4 acc, crossing, rest, unused;
    };
    static_assert(sizeof(Start) == kCarryPerPixel * sizeof(Float4));
    Start start{};
    start.rest = {0.0f, INFINITY, 0.0f, 0.0f};
    cl_call("clEnqueueFillBuffer (brick state)", [&] {
      return dev->queue.enqueueFillBuffer(carry_buffer, start, 0, pixels * sizeof(Start));
    });
    cl_call("clEnqueueFillBuffer (image)", [&] {
      return dev->queue.enqueueFillBuffer(image_buffer, Float4{}, 0, pixels * sizeof(Float4));
    });
    cl_call("clEnqueueFillBuffer (depth)", [&] {
      return dev->queue.enqueueFillBuffer(depth_buffer, cl_float(INFINITY), 0,
                                          pixels * sizeof(cl_float));
    });
    cl_call("clEnqueueFillBuffer (sample counts)", [&] {
      return dev->queue.enqueueFillBuffer(count_buffer, cl_uint(0), 0, pixels * sizeof(cl_uint));
    });
    if (blend) {
      cl_call("clEnqueueFillBuffer (values)", [&] {
        return dev->queue.enqueueFillBuffer(value_buffer, cl_float(NAN), 0,
                                            pixels * sizeof(cl_float));
      });
    }
  }

  void ensure_carry(std::size_t pixels) {
    if (pixels <= carry_capacity) return;
    carry_buffer = cl_call("clCreateBuffer (brick carry)", [&] {
      return cl::Buffer(dev->context, CL_MEM_READ_WRITE, kCarryPerPixel * pixels * sizeof(Float4));
    });
    carry_capacity = pixels;
  }

  // Blend max and min: each macro-cell's value range, for skipping cells
  // that cannot change a ray's extreme.
  void ensure_cell_ranges() {
    if (cell_ranges()) return;
    std::vector<float> ranges(2 * macro.lo.size());
    for (std::size_t c = 0; c < macro.lo.size(); ++c) {
      ranges[2 * c] = macro.lo[c];
      ranges[2 * c + 1] = macro.hi[c];
    }
    cell_ranges = make_buffer(dev->context, ranges.data(), ranges.size() * sizeof(float),
                              "clCreateBuffer (cell ranges)");
  }

  // The per-pixel values of the blend modes (max, min, average).
  void ensure_values() {
    if (value_buffer()) return;
    value_buffer = cl_call("clCreateBuffer (values)", [&] {
      return cl::Buffer(dev->context, CL_MEM_WRITE_ONLY, pixel_capacity * sizeof(cl_float));
    });
  }
};

}  // namespace detail

Renderer::Renderer(Device& device) : impl_(std::make_unique<detail::RendererImpl>(device.impl())) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::set_volume(const Volume& volume) {
  auto& r = *impl_;
  // The device gets the voxels at the first render, whole or in bricks
  // (of at most 2^31 - 1 voxels each: the kernels index with 32 bits).
  r.volume_buffer = cl::Buffer();
  r.brick_buffers.clear();
  r.bricks.clear();
  r.brick_grid = glm::ivec3(0);
  r.volume = volume;
  r.macro = detail::build_macro_grid(volume);
  r.skip.clear();
  r.cell_ranges = cl::Buffer();
}

void Renderer::set_transfer_function(const TransferFunction& tf) {
  impl_->tf = tf;
  ++impl_->tf_version;
}

const RenderStats& Renderer::last_stats() const { return impl_->stats; }

Image Renderer::render(const Camera& camera, const RenderSettings& settings,
                       const RenderTuning& tuning) {
  auto& r = *impl_;
  if (!r.volume) throw Error("Renderer::render: no volume set");
  if (!r.tf) set_transfer_function(TransferFunction::default_for_volume());
  const detail::RenderParams params =
      detail::make_render_params(*r.volume, *r.tf, camera, settings, tuning);
  const std::size_t pixels = std::size_t(settings.width) * settings.height;
  // Bricks: as asked, or as few as let each fit one device allocation
  // (grids only: closed-form fields read no voxels).
  glm::ivec3 grid(1);
  const int ghost = detail::brick_ghost(*r.volume, settings);
  const bool cpu = r.dev->info.type == DeviceType::CPU;
  if (detail::field_option(*r.volume, settings) == CLR_FIELD_GRID) {
    // On CPUs, z-slabs: the device reads them in place.
    grid = detail::fitting_bricks(*r.volume, tuning.bricks, ghost, r.dev->info.max_alloc_bytes,
                                  cpu && tuning.bricks == glm::ivec3(1));
  } else if (r.volume->voxel_count() > detail::kMaxBrickVoxels) {
    throw InputError("volume of " + std::to_string(r.volume->voxel_count()) +
                     " voxels is too large for a closed-form field's grid (at most 2^31 - 1)");
  }
  const bool bricked = grid != glm::ivec3(1);
  std::vector<detail::Allocation> volume_buffers;
  bool streaming = false;  // the bricks pass through the device one at a time
  if (bricked) {
    const std::vector<detail::Brick> bricks = detail::split_bricks(r.volume->dims(), grid, ghost);
    std::size_t total = 0, largest = 0;
    for (const detail::Brick& b : bricks) {
      const std::size_t bytes = detail::brick_bytes(b, r.volume->type());
      if (bytes / voxel_size(r.volume->type()) > detail::kMaxBrickVoxels) {
        throw InputError("bricks of " + std::to_string(bytes / voxel_size(r.volume->type())) +
                         " voxels are too large (at most 2^31 - 1 each): ask for more bricks");
      }
      if (cpu && detail::is_slab(b, r.volume->dims())) continue;  // used in place
      total += bytes;
      largest = std::max(largest, bytes);
      volume_buffers.push_back({"volume brick", bytes});
    }
    // Bricks the device's memory cannot hold all at once stream through it
    // (out of core): each is uploaded for its pass and released after.
    const std::size_t others =
        kCarryPerPixel * pixels * sizeof(detail::Float4) + (std::size_t(64) << 20);
    if (total + others > r.dev->info.global_mem_bytes) {
      streaming = true;
      volume_buffers = {{"volume brick", largest}};
    }
    volume_buffers.push_back({"brick carry", kCarryPerPixel * pixels * sizeof(detail::Float4)});
  } else {
    volume_buffers.push_back({"volume", r.volume->bytes().size()});
  }
  r.check_memory(settings, tuning, std::move(volume_buffers));
  const bool preintegrated = settings.classification == Classification::Preintegrated;
  std::optional<TransferFunction> effective;  // made only if a table is rebuilt
  const auto get_effective = [&]() -> const TransferFunction& {
    if (!effective) effective = detail::effective_transfer_function(*r.tf, *r.volume, settings);
    return *effective;
  };
  r.ensure_tf_table(get_effective, settings, tuning);
  r.ensure_isosurfaces(settings);
  r.ensure_skip_flags(get_effective, settings, tuning);
  r.stats.table_ms = 0.0;
  r.stats.table_rebuilt = false;
  if (preintegrated) {
    const detail::PreintegrationKey key = r.table_key(settings);
    if (!r.table.holds(key)) {
      r.stats.table_ms = r.build_table(get_effective(), settings, key);
      r.stats.table_rebuilt = true;
    }
  }
  r.ensure_pixels(pixels);
  const bool blend = settings.blend != Blend::Composite;
  if (blend) r.ensure_values();

  // The check costs about 15 % per segment on PoCL where nothing is empty
  // (measured on the Coulomb scene), so it is compiled in only when at least
  // a tenth of the macro-cells can be skipped.
  // Blend max and min decide per ray as they go, so no fraction is known:
  // always on (bench: see docs/api.md).
  const bool extreme_skip = settings.blend == Blend::Max || settings.blend == Blend::Min;
  const bool skipping = detail::uses_empty_space_skipping(*r.volume, settings, tuning) &&
                        (extreme_skip || r.empty_fraction >= 0.1);
  if (skipping && extreme_skip) r.ensure_cell_ranges();
  const int lanes = detail::rays_per_item(tuning, r.dev->info.type == DeviceType::CPU);
  const detail::Tile tile = detail::lane_tile(lanes);
  if (bricked) {
    if (streaming) {
      r.release_bricks();
      r.bricks = detail::split_bricks(r.volume->dims(), grid, ghost);
    } else {
      r.ensure_bricks(grid, ghost);
    }
    r.ensure_carry(pixels);
  } else {
    r.ensure_volume();
  }
  const cl::Program& program = r.dev->programs.get(
      "raymarch.cl",
      detail::raymarch_options(*r.volume, settings, tuning, skipping, lanes, bricked));
  cl::Kernel kernel =
      detail::cl_call("clCreateKernel (raymarch)", [&] { return cl::Kernel(program, "raymarch"); });
  const std::vector<detail::Float4> lights = detail::world_lights(camera, *r.volume, settings);
  cl::Buffer light_buffer =
      detail::make_buffer(r.dev->context, lights.data(), lights.size() * sizeof(detail::Float4),
                          "clCreateBuffer (lights)");
  const std::vector<detail::Float4> clip = detail::clip_half_spaces(settings);
  cl::Buffer clip_buffer =
      clip.empty() ? r.dummy_buffer
                   : detail::make_buffer(r.dev->context, clip.data(),
                                         clip.size() * sizeof(detail::Float4),
                                         "clCreateBuffer (clip planes)");
  // By the names of kernels/raymarch.cl's signature; unused inputs get a
  // one-element dummy.
  detail::KernelArgs args(kernel);
  args.set("params", params)
      .set("volume", bricked ? r.dummy_buffer : r.volume_buffer)  // bricks: set per pass
      .set("tf", r.tf_table.buffer)
      .set("table", preintegrated ? r.table.buffer : r.dummy_buffer)
      .set("iso", r.isosurfaces.buffer)
      .set("iso_count", cl_int(r.iso_count))
      .set("lights", light_buffer)
      .set("skip", skipping && !extreme_skip ? r.skip.buffer : r.dummy_buffer)
      .set("cell_range", skipping && extreme_skip ? r.cell_ranges : r.dummy_buffer)
      .set("clip", clip_buffer)
      .set("image", r.image_buffer)
      .set("values", blend ? r.value_buffer : r.dummy_buffer)
      .set("depths", r.depth_buffer)
      .set("sample_counts", r.count_buffer)
      .set("carry", bricked ? r.carry_buffer : r.dummy_buffer)
      .check_complete();
  // One pass, or one per brick in an order every ray meets them in.
  std::vector<int> order = {0};
  if (bricked) {
    const glm::dvec3 inv(params.inv_spacing.x, params.inv_spacing.y, params.inv_spacing.z);
    const glm::dvec3 eye(params.eye.x, params.eye.y, params.eye.z);
    const glm::dvec3 origin(params.origin.x, params.origin.y, params.origin.z);
    const glm::dvec3 forward(params.forward.x, params.forward.y, params.forward.z);
    order = detail::visibility_order(r.bricks, grid,
                                     params.projection == CLR_PROJECTION_PERSPECTIVE,
                                     (eye - origin) * inv, forward * inv);
  }
  const RayFrame frame = make_ray_frame(camera, r.volume->box_min(), r.volume->box_max(),
                                       double(settings.width) / settings.height);
  if (bricked) {
    // Every ray's fresh state, and the outputs of a ray that meets no brick
    // (a miss): each pass then runs only over the pixels its brick can
    // reach. (A full first pass instead left one of PoCL's threads idle
    // where bricks split the screen into halves of unequal work.)
    r.fill_brick_start(pixels, blend);
  }
  std::vector<cl::Event> passes(order.size());
  cl::Buffer streamed;  // streaming: the current pass's brick
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (bricked) {
      const detail::Brick& b = r.bricks[std::size_t(order[k])];
      detail::RenderParams p = params;
      p.brick_origin = {b.origin.x, b.origin.y, b.origin.z, 0};
      p.brick_dims = {b.dims.x, b.dims.y, b.dims.z, 0};
      const auto bound = [](bool open, int face, float infinity) {
        return open ? infinity : float(face);
      };
      p.own_lo = {bound(b.open_lo.x, b.own_lo.x, -INFINITY), bound(b.open_lo.y, b.own_lo.y, -INFINITY),
                  bound(b.open_lo.z, b.own_lo.z, -INFINITY), 0.0f};
      p.own_hi = {bound(b.open_hi.x, b.own_hi.x, INFINITY), bound(b.open_hi.y, b.own_hi.y, INFINITY),
                  bound(b.open_hi.z, b.own_hi.z, INFINITY), 0.0f};
      // Streaming: the brick is uploaded for its pass; the queue holds it
      // until the pass is done, and the next upload waits for that.
      if (streaming) {
        r.dev->queue.finish();  // the previous pass is done with its brick
        streamed = r.upload_brick(b);
      }
      args.set("params", p)
          .set("volume", streaming ? streamed : r.brick_buffers[std::size_t(order[k])]);
    }
    // Tiles of pixels: all of them for the first pass (which starts every
    // ray's state), later only those whose rays can meet the brick (the
    // others' state stays as it is in `carry`).
    int tx0 = 0, ty0 = 0;
    int tx1 = (settings.width + tile.width - 1) / tile.width;
    int ty1 = (settings.height + tile.height - 1) / tile.height;
    if (bricked) {
      const detail::Brick& b = r.bricks[std::size_t(order[k])];
      const glm::dvec3 lo = r.volume->origin() + glm::dvec3(b.own_lo) * r.volume->spacing();
      const glm::dvec3 hi = r.volume->origin() + glm::dvec3(b.own_hi) * r.volume->spacing();
      const detail::PixelRect px =
          detail::screen_rect(frame, lo, hi, settings.width, settings.height);
      // In whole blocks of 8 x 8 tiles: PoCL picks the work-group size
      // from the global size, and for sizes with no such factor took tiny
      // groups, which made each pass cost nearly a whole frame.
      constexpr int kBlock = 8;
      tx0 = px.x0 / tile.width / kBlock * kBlock;
      ty0 = px.y0 / tile.height / kBlock * kBlock;
      tx1 = std::min(tx1, ((px.x1 + tile.width - 1) / tile.width + kBlock - 1) / kBlock * kBlock);
      ty1 = std::min(ty1, ((px.y1 + tile.height - 1) / tile.height + kBlock - 1) / kBlock * kBlock);
      if (px.x1 <= px.x0 || px.y1 <= px.y0) continue;
    }
    detail::cl_call("clEnqueueNDRangeKernel (raymarch)", [&] {
      return r.dev->queue.enqueueNDRangeKernel(
          kernel, cl::NDRange(std::size_t(tx0), std::size_t(ty0)),
          cl::NDRange(std::size_t(tx1 - tx0), std::size_t(ty1 - ty0)), cl::NullRange, nullptr,
          &passes[k]);
    });
  }
  Image image(settings.width, settings.height);
  std::vector<cl_uint> counts(pixels);
  detail::cl_call("clEnqueueReadBuffer (image)", [&] {
    r.dev->queue.enqueueReadBuffer(r.image_buffer, CL_TRUE, 0, pixels * sizeof(detail::Float4),
                                   image.rgba.data());
    image.depth.resize(pixels);
    r.dev->queue.enqueueReadBuffer(r.depth_buffer, CL_TRUE, 0, pixels * sizeof(cl_float),
                                   image.depth.data());
    if (blend) {
      image.value.resize(pixels);
      r.dev->queue.enqueueReadBuffer(r.value_buffer, CL_TRUE, 0, pixels * sizeof(cl_float),
                                     image.value.data());
    }
    return r.dev->queue.enqueueReadBuffer(r.count_buffer, CL_TRUE, 0, pixels * sizeof(cl_uint),
                                          counts.data());
  });
  r.stats.kernel_ms = 0.0;
  for (const cl::Event& e : passes) {
    if (e()) r.stats.kernel_ms += detail::event_ms(e);  // passes with no pixels have none
  }
  r.stats.bricks = grid;
  r.stats.samples = 0;
  for (cl_uint c : counts) r.stats.samples += c;
  return image;
}

}  // namespace clrender
