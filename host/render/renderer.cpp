#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <clrender/sort_last.hpp>
#include <functional>
#include <optional>
#include <tuple>

#include "cl/buffers.hpp"
#include "cl/device_impl.hpp"
#include "cl/device_limits.hpp"
#include "cl/kernel_args.hpp"
#include "core/voxel_memory.hpp"
#include "render/bricks.hpp"
#include "render/empty_space.hpp"
#include "render/kernel_params.hpp"
#include "render/preintegration.hpp"
#include "render/voxel_layout.hpp"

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

// A render's set-up, everything but its passes (RendererImpl::prepare).
struct Frame {
  RenderParams params;
  glm::ivec3 grid{1};
  bool bricked = false;
  bool streaming = false;  // the bricks pass through the device one at a time
  bool blend = false;
  int voxel_block = 0;     // the layout of the unbricked volume (CLR_VOXEL_BLOCK)
  std::size_t pixels = 0;
  Tile tile;
  cl::Kernel kernel;
  std::optional<KernelArgs> args;   // of `kernel`: a Frame is not moved once prepared
  cl::Buffer lights, clip;          // the kernel's arguments need them alive
  std::vector<int> order = {0};    // bricks front to back
  RayFrame frame;
  std::vector<cl::Event> passes;
};

struct RendererImpl {
  DeviceImpl* dev;
  std::optional<Volume> volume;
  std::optional<TransferFunction> tf;
  std::uint64_t tf_version = 0;
  cl::Buffer volume_buffer, dummy_buffer;  // the whole volume (made by ensure_volume)
  int volume_block = 0;                    // volume_buffer's layout (CLR_VOXEL_BLOCK)
  std::shared_ptr<std::byte> blocked_voxels;  // on a CPU, what a blocked volume_buffer uses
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
  // Sort-last: the frame begin_march set up, and its bricks.
  std::unique_ptr<Frame> marching;
  std::vector<int> marching_bricks;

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
  // Elsewhere the device gets a copy. In the blocked layout (voxel_block >
  // 0, voxel_layout.hpp) it always gets a copy, written once on the host
  // (where a CPU device then reads it).
  void ensure_volume(int voxel_block) {
    if (volume_buffer() && volume_block == voxel_block) return;
    volume_buffer = cl::Buffer();
    blocked_voxels.reset();
    volume_block = voxel_block;
    if (voxel_block > 0) {
      const std::size_t bytes = volume_bytes(voxel_block);
      check_allocation(dev->info, bytes, "volume (blocked)");
      std::shared_ptr<std::byte> blocked = allocate_voxel_memory(bytes);
      if (!blocked) {
        throw Error("Renderer: out of host memory for the blocked volume's " +
                    std::to_string(bytes) + " bytes");
      }
      write_blocked_voxels(*volume, voxel_block, blocked.get());
      if (dev->info.type == DeviceType::CPU) {
        volume_buffer = cl_call("clCreateBuffer (volume, blocked)", [&] {
          return cl::Buffer(dev->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes,
                            blocked.get());
        });
        blocked_voxels = std::move(blocked);
      } else {
        volume_buffer = make_buffer(dev->context, blocked.get(), bytes, "clCreateBuffer (volume)");
      }
      return;
    }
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

  // The bytes of the unbricked volume on the device in the layout
  // `voxel_block` (0: linear).
  std::size_t volume_bytes(int voxel_block) const {
    if (voxel_block == 0) return volume->bytes().size();
    return blocked_voxel_count(volume->dims(), voxel_block) * voxel_size(volume->type());
  }

  // The layout of the unbricked volume on the device: blocked where the
  // tuning asks for it and its copy fits one allocation and 32-bit indices.
  int voxel_block(const RenderSettings& settings, const RenderTuning& tuning) const {
    if (tuning.voxel_layout != VoxelLayout::Blocked) return 0;
    if (field_option(*volume, settings) != CLR_FIELD_GRID) return 0;
    if (blocked_voxel_count(volume->dims(), kVoxelBlock) > kMaxBrickVoxels ||
        volume_bytes(kVoxelBlock) > dev->info.max_alloc_bytes) {
      return 0;
    }
    return kVoxelBlock;
  }

  // The bricks of `grid`; of a part of a volume (Volume::part), those it
  // holds are stored as the part's whole box (its voxels as they are: in
  // place on a CPU, else one copy), which holds their ghost layers.
  std::vector<Brick> stored_bricks(glm::ivec3 grid, int ghost) const {
    std::vector<Brick> all = split_bricks(volume->dims(), grid, ghost);
    if (!volume->is_part()) return all;
    const VoxelBox box = volume->stored();
    for (Brick& b : all) {
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        inside &= b.origin[a] >= box.lo[a] && b.origin[a] + b.dims[a] <= box.lo[a] + box.dims[a];
      }
      if (!inside) continue;
      b.origin = box.lo;
      b.dims = box.dims;
    }
    return all;
  }

  // Throws unless a part of a volume (Volume::part) stores brick `b`.
  void check_stored(const Brick& b) const {
    const VoxelBox box = volume->stored();
    for (int a = 0; a < 3; ++a) {
      if (b.origin[a] < box.lo[a] || b.origin[a] + b.dims[a] > box.lo[a] + box.dims[a]) {
        throw Error("Renderer: the volume part holds voxels " + std::to_string(box.lo[a]) +
                    " to " + std::to_string(box.lo[a] + box.dims[a] - 1) + " of axis " +
                    std::to_string(a) + ", not all of its brick's " + std::to_string(b.origin[a]) +
                    " to " + std::to_string(b.origin[a] + b.dims[a] - 1));
      }
    }
  }

  // Whether brick `b` is a contiguous slab of the stored voxels (which a
  // CPU device may use in place).
  bool in_place(const Brick& b) const {
    const VoxelBox box = volume->stored();
    return b.origin.x == box.lo.x && b.origin.y == box.lo.y && b.dims.x == box.dims.x &&
           b.dims.y == box.dims.y;
  }

  // One brick on the device: on a CPU, a slab of page-aligned voxels is
  // used in place (as ensure_volume does with the whole volume); anything
  // else is copied from the volume's voxels by rectangle.
  cl::Buffer upload_brick(const Brick& b) {
    check_stored(b);
    const std::size_t es = voxel_size(volume->type());
    const VoxelBox box = volume->stored();
    const glm::ivec3 n = box.dims, at = b.origin - box.lo;
    const std::size_t bytes = brick_bytes(b, volume->type());
    check_allocation(dev->info, bytes, "volume brick");
    if (dev->info.type == DeviceType::CPU && in_place(b)) {
      const std::byte* start =
          volume->bytes().data() + std::size_t(at.z) * std::size_t(n.x) * n.y * es;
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
          {std::size_t(at.x) * es, std::size_t(at.y), std::size_t(at.z)},
          {std::size_t(b.dims.x) * es, std::size_t(b.dims.y), std::size_t(b.dims.z)},
          std::size_t(b.dims.x) * es, std::size_t(b.dims.x) * es * b.dims.y,
          std::size_t(n.x) * es, std::size_t(n.x) * es * n.y, volume->bytes().data());
    });
    return buffer;
  }

  // The bricks of `grid` with `ghost` voxels of ghost layer, each its own
  // buffer once a pass needs it (brick_buffer), kept while the grid and
  // ghost stay.
  void ensure_bricks(glm::ivec3 grid, int ghost) {
    if (brick_grid == grid && brick_ghost == ghost && !brick_buffers.empty()) return;
    release_bricks();
    bricks = stored_bricks(grid, ghost);
    brick_buffers.resize(bricks.size());
    brick_grid = grid;
    brick_ghost = ghost;
  }

  const cl::Buffer& brick_buffer(std::size_t index) {
    if (!brick_buffers[index]()) brick_buffers[index] = upload_brick(bricks[index]);
    return brick_buffers[index];
  }

  void release_bricks() {
    brick_buffers.clear();
    brick_grid = glm::ivec3(0);
  }

  // The state a ray starts with (fresh_ray_states' pixel: what the kernel
  // starts a ray with, and a miss's outputs).
  void fill_brick_start(std::size_t pixels, bool blend) {
    struct alignas(16) Start {
      Float4 state[kCarryPerPixel];
    };
    static_assert(sizeof(Start) == RayStates::kFloats * sizeof(float));
    Start start;
    const RayStates fresh = fresh_ray_states(1, {0, 0, 1, 1, {}});
    std::memcpy(&start, fresh.data.data(), sizeof(start));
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


  // Everything a render needs before its passes: tables, buffers, the
  // kernel and its arguments, the bricks' order. `subset`: sort-last
  // (Renderer::march): only these bricks of tuning.bricks are needed here.
  void prepare(Frame& f, const Camera& camera, const RenderSettings& settings,
               const RenderTuning& tuning, const std::vector<int>* subset) {
    if (!volume) throw Error("Renderer::render: no volume set");
    if (!tf) {
      tf = TransferFunction::default_for_volume();
      ++tf_version;
    }
    f.params = make_render_params(*volume, *tf, camera, settings, tuning);
    f.pixels = std::size_t(settings.width) * settings.height;
    // Bricks: as asked, or as few as let each fit one device allocation
    // (grids only: closed-form fields read no voxels).
    const int ghost = detail::brick_ghost(*volume, settings);
    const bool cpu = dev->info.type == DeviceType::CPU;
    if (subset) {
      if (field_option(*volume, settings) != CLR_FIELD_GRID) {
        throw InputError("sort-last rendering needs a voxel grid (field evaluation 'grid')");
      }
      f.grid = tuning.bricks;
    } else if (field_option(*volume, settings) == CLR_FIELD_GRID) {
      // On CPUs, z-slabs: the device reads them in place.
      f.grid = fitting_bricks(*volume, tuning.bricks, ghost, dev->info.max_alloc_bytes,
                              cpu && tuning.bricks == glm::ivec3(1));
    } else if (volume->voxel_count() > kMaxBrickVoxels) {
      throw InputError("volume of " + std::to_string(volume->voxel_count()) +
                       " voxels is too large for a closed-form field's grid (at most 2^31 - 1)");
    }
    f.bricked = subset || f.grid != glm::ivec3(1);
    if (volume->is_part() && !subset) {
      throw Error("Renderer::render: the volume is a part of one (Volume::part): march its bricks");
    }
    std::vector<Allocation> volume_buffers;
    if (f.bricked) {
      const std::vector<Brick> all = stored_bricks(f.grid, ghost);
      std::size_t total = 0, largest = 0;
      for (std::size_t i = 0; i < all.size(); ++i) {
        const Brick& b = all[i];
        if (subset && std::find(subset->begin(), subset->end(), int(i)) == subset->end()) continue;
        check_stored(b);
        const std::size_t bytes = brick_bytes(b, volume->type());
        if (bytes / voxel_size(volume->type()) > kMaxBrickVoxels) {
          throw InputError("bricks of " + std::to_string(bytes / voxel_size(volume->type())) +
                           " voxels are too large (at most 2^31 - 1 each): ask for more bricks");
        }
        if (cpu && in_place(b)) continue;  // used in place
        total += bytes;
        largest = std::max(largest, bytes);
        volume_buffers.push_back({"volume brick", bytes});
      }
      // Bricks the device's memory cannot hold all at once stream through it
      // (out of core): each is uploaded for its pass and released after.
      const std::size_t others =
          kCarryPerPixel * f.pixels * sizeof(Float4) + (std::size_t(64) << 20);
      if (!subset && total + others > dev->info.global_mem_bytes) {
        f.streaming = true;
        volume_buffers = {{"volume brick", largest}};
      }
      volume_buffers.push_back({"brick carry", kCarryPerPixel * f.pixels * sizeof(Float4)});
    } else {
      f.voxel_block = voxel_block(settings, tuning);
      volume_buffers.push_back({"volume", volume_bytes(f.voxel_block)});
    }
    check_memory(settings, tuning, std::move(volume_buffers));
    const bool preintegrated = settings.classification == Classification::Preintegrated;
    std::optional<TransferFunction> effective;  // made only if a table is rebuilt
    const auto get_effective = [&]() -> const TransferFunction& {
      if (!effective) effective = effective_transfer_function(*tf, *volume, settings);
      return *effective;
    };
    ensure_tf_table(get_effective, settings, tuning);
    ensure_isosurfaces(settings);
    ensure_skip_flags(get_effective, settings, tuning);
    stats.table_ms = 0.0;
    stats.table_rebuilt = false;
    if (preintegrated) {
      const PreintegrationKey key = table_key(settings);
      if (!table.holds(key)) {
        stats.table_ms = build_table(get_effective(), settings, key);
        stats.table_rebuilt = true;
      }
    }
    ensure_pixels(f.pixels);
    f.blend = settings.blend != Blend::Composite;
    if (f.blend) ensure_values();

    // The check costs about 15 % per segment on PoCL where nothing is empty
    // (measured on the Coulomb scene), so it is compiled in only when at least
    // a tenth of the macro-cells can be skipped.
    // Blend max and min decide per ray as they go, so no fraction is known:
    // always on (bench: see docs/api.md).
    const bool extreme_skip = settings.blend == Blend::Max || settings.blend == Blend::Min;
    const bool skipping = uses_empty_space_skipping(*volume, settings, tuning) &&
                          (extreme_skip || empty_fraction >= 0.1);
    if (skipping && extreme_skip) ensure_cell_ranges();
    const int lanes = rays_per_item(tuning, cpu);
    f.tile = lane_tile(lanes);
    if (f.bricked) {
      if (f.streaming) {
        release_bricks();
        bricks = stored_bricks(f.grid, ghost);
      } else {
        ensure_bricks(f.grid, ghost);
      }
      ensure_carry(f.pixels);
    } else {
      ensure_volume(f.voxel_block);
    }
    MarchVariant variant;
    variant.skip_empty = skipping;
    variant.lanes = lanes;
    variant.bricked = f.bricked;
    variant.voxel_block = f.voxel_block;
    variant.prefetch = field_option(*volume, settings) == CLR_FIELD_GRID
                           ? prefetch_distance(tuning, cpu, volume->bytes().size())
                           : 0;
    const cl::Program& program =
        dev->programs.get("raymarch.cl", raymarch_options(*volume, settings, tuning, variant));
    f.kernel =
        cl_call("clCreateKernel (raymarch)", [&] { return cl::Kernel(program, "raymarch"); });
    const std::vector<Float4> lights = world_lights(camera, *volume, settings);
    f.lights = make_buffer(dev->context, lights.data(), lights.size() * sizeof(Float4),
                           "clCreateBuffer (lights)");
    const std::vector<Float4> clip = clip_half_spaces(settings);
    f.clip =
        clip.empty() ? dummy_buffer
                     : make_buffer(dev->context, clip.data(), clip.size() * sizeof(Float4),
                                   "clCreateBuffer (clip planes)");
    // By the names of kernels/raymarch.cl's signature; unused inputs get a
    // one-element dummy.
    f.args.emplace(f.kernel);
    f.args->set("params", f.params)
        .set("volume", f.bricked ? dummy_buffer : volume_buffer)  // bricks: set per pass
        .set("tf", tf_table.buffer)
        .set("table", preintegrated ? table.buffer : dummy_buffer)
        .set("iso", isosurfaces.buffer)
        .set("iso_count", cl_int(iso_count))
        .set("lights", f.lights)
        .set("skip", skipping && !extreme_skip ? skip.buffer : dummy_buffer)
        .set("cell_range", skipping && extreme_skip ? cell_ranges : dummy_buffer)
        .set("clip", f.clip)
        .set("image", image_buffer)
        .set("values", f.blend ? value_buffer : dummy_buffer)
        .set("depths", depth_buffer)
        .set("sample_counts", count_buffer)
        .set("carry", f.bricked ? carry_buffer : dummy_buffer)
        .check_complete();
    // One pass, or one per brick in an order every ray meets them in.
    f.frame = make_ray_frame(camera, volume->box_min(), volume->box_max(),
                             double(settings.width) / settings.height);
    if (f.bricked) f.order = frame_order(*volume, f.frame, bricks, f.grid);
  }

  // The passes of `which` (bricks, in order; {0} unbricked) over the
  // pixels [x0, x1) x [y0, y1) (whole blocks of 8 x 8 lane tiles but at the
  // image's far edges: sort_last.hpp's pieces).
  void run_passes(Frame& f, const std::vector<int>& which, int x0, int y0, int x1, int y1) {
    const int width = int(f.params.width), height = int(f.params.height);
    cl::Buffer streamed;  // streaming: the current pass's brick (alive until enqueued)
    for (int index : which) {
      if (f.bricked) {
        const Brick& b = bricks[std::size_t(index)];
        RenderParams p = f.params;
        p.brick_origin = {b.origin.x, b.origin.y, b.origin.z, 0};
        p.brick_dims = {b.dims.x, b.dims.y, b.dims.z, 0};
        const auto bound = [](bool open, int face, float infinity) {
          return open ? infinity : float(face);
        };
        p.own_lo = {bound(b.open_lo.x, b.own_lo.x, -INFINITY),
                    bound(b.open_lo.y, b.own_lo.y, -INFINITY),
                    bound(b.open_lo.z, b.own_lo.z, -INFINITY), 0.0f};
        p.own_hi = {bound(b.open_hi.x, b.own_hi.x, INFINITY),
                    bound(b.open_hi.y, b.own_hi.y, INFINITY),
                    bound(b.open_hi.z, b.own_hi.z, INFINITY), 0.0f};
        // Streaming: the brick is uploaded for its pass; the queue holds it
        // until the pass is done, and the next upload waits for that.
        if (f.streaming) {
          dev->queue.finish();  // the previous pass is done with its brick
          streamed = upload_brick(b);
        }
        f.args->set("params", p)
            .set("volume", f.streaming ? streamed : brick_buffer(std::size_t(index)));
      }
      // Tiles of pixels: all of them unbricked, else only those whose rays
      // can meet the brick (the others' state stays as it is in `carry`).
      int tx0 = x0 / f.tile.width, ty0 = y0 / f.tile.height;
      int tx1 = (x1 + f.tile.width - 1) / f.tile.width;
      int ty1 = (y1 + f.tile.height - 1) / f.tile.height;
      if (f.bricked) {
        const PixelRect px =
            brick_rect(*volume, f.frame, bricks[std::size_t(index)], width, height);
        if (px.x1 <= px.x0 || px.y1 <= px.y0) continue;
        // In whole blocks of 8 x 8 tiles: PoCL picks the work-group size
        // from the global size, and for sizes with no such factor took tiny
        // groups, which made each pass cost nearly a whole frame.
        constexpr int kBlock = 8;
        tx0 = std::max(tx0, px.x0 / f.tile.width / kBlock * kBlock);
        tx1 = std::min(tx1,
                       ((px.x1 + f.tile.width - 1) / f.tile.width + kBlock - 1) / kBlock * kBlock);
        ty0 = std::max(ty0, px.y0 / f.tile.height / kBlock * kBlock);
        ty1 = std::min(
            ty1, ((px.y1 + f.tile.height - 1) / f.tile.height + kBlock - 1) / kBlock * kBlock);
        if (tx1 <= tx0 || ty1 <= ty0) continue;
      }
      f.passes.emplace_back();
      cl_call("clEnqueueNDRangeKernel (raymarch)", [&] {
        return dev->queue.enqueueNDRangeKernel(
            f.kernel, cl::NDRange(std::size_t(tx0), std::size_t(ty0)),
            cl::NDRange(std::size_t(tx1 - tx0), std::size_t(ty1 - ty0)), cl::NullRange, nullptr,
            &f.passes.back());
      });
    }
  }

  // The frame's kernel time and grid (samples: the caller's).
  void finish_stats(const Frame& f) {
    dev->queue.finish();
    stats.kernel_ms = 0.0;
    for (const cl::Event& e : f.passes) stats.kernel_ms += event_ms(e);
    stats.bricks = f.grid;
    stats.voxel_layout = f.voxel_block > 0 ? VoxelLayout::Blocked : VoxelLayout::Linear;
    stats.samples = 0;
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

Renderer::Renderer(const std::vector<Device*>& devices) {
  if (devices.empty() || std::find(devices.begin(), devices.end(), nullptr) != devices.end()) {
    throw Error("Renderer: no device");
  }
  impl_ = std::make_unique<detail::RendererImpl>(devices[0]->impl());
  for (std::size_t k = 1; k < devices.size(); ++k) {
    others_.push_back(std::make_unique<Renderer>(*devices[k]));
  }
}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::set_volume(const Volume& volume) {
  auto& r = *impl_;
  // The device gets the voxels at the first render, whole or in bricks
  // (of at most 2^31 - 1 voxels each: the kernels index with 32 bits).
  r.volume_buffer = cl::Buffer();
  r.blocked_voxels.reset();
  r.brick_buffers.clear();
  r.bricks.clear();
  r.brick_grid = glm::ivec3(0);
  r.marching.reset();
  r.volume = volume;
  for (auto& o : others_) o->set_volume(volume);
  r.macro = detail::build_macro_grid(volume);
  r.skip.clear();
  r.cell_ranges = cl::Buffer();
}

void Renderer::set_transfer_function(const TransferFunction& tf) {
  impl_->marching.reset();
  for (auto& o : others_) o->set_transfer_function(tf);
  impl_->tf = tf;
  ++impl_->tf_version;
}

const RenderStats& Renderer::last_stats() const { return impl_->stats; }

const Volume* Renderer::volume() const { return impl_->volume ? &*impl_->volume : nullptr; }

Image Renderer::render(const Camera& camera, const RenderSettings& settings,
                       const RenderTuning& tuning) {
  auto& r = *impl_;
  if (!others_.empty()) return render_on_devices(camera, settings, tuning);
  r.marching.reset();  // its arguments may name buffers this render replaces
  detail::Frame f;     // not moved: its `args` refer to its kernel
  r.prepare(f, camera, settings, tuning, nullptr);
  if (f.bricked) {
    // Every ray's fresh state, and the outputs of a ray that meets no brick
    // (a miss): each pass then runs only over the pixels its brick can
    // reach. (A full first pass instead left one of PoCL's threads idle
    // where bricks split the screen into halves of unequal work.)
    r.fill_brick_start(f.pixels, f.blend);
  }
  r.run_passes(f, f.order, 0, 0, settings.width, settings.height);
  Image image(settings.width, settings.height);
  std::vector<cl_uint> counts(f.pixels);
  detail::cl_call("clEnqueueReadBuffer (image)", [&] {
    r.dev->queue.enqueueReadBuffer(r.image_buffer, CL_TRUE, 0, f.pixels * sizeof(detail::Float4),
                                   image.rgba.data());
    image.depth.resize(f.pixels);
    r.dev->queue.enqueueReadBuffer(r.depth_buffer, CL_TRUE, 0, f.pixels * sizeof(cl_float),
                                   image.depth.data());
    if (f.blend) {
      image.value.resize(f.pixels);
      r.dev->queue.enqueueReadBuffer(r.value_buffer, CL_TRUE, 0, f.pixels * sizeof(cl_float),
                                     image.value.data());
    }
    return r.dev->queue.enqueueReadBuffer(r.count_buffer, CL_TRUE, 0, f.pixels * sizeof(cl_uint),
                                          counts.data());
  });
  r.finish_stats(f);
  for (cl_uint c : counts) r.stats.samples += c;
  return image;
}

Image Renderer::render_on_devices(const Camera& camera, const RenderSettings& settings,
                                  const RenderTuning& tuning) {
  auto& r = *impl_;
  if (!r.volume) throw Error("Renderer::render: no volume set");
  if (!r.tf) set_transfer_function(TransferFunction::default_for_volume());
  std::vector<Renderer*> renderers = {this};
  for (auto& o : others_) renderers.push_back(o.get());
  RenderTuning t = tuning;
  if (t.bricks == glm::ivec3(1)) t.bricks = sort_last_grid(r.volume->dims(), int(renderers.size()));
  const std::size_t bricks = std::size_t(t.bricks.x) * t.bricks.y * t.bricks.z;
  std::vector<int> owner(bricks);
  for (std::size_t b = 0; b < bricks; ++b) owner[b] = int(b * renderers.size() / bricks);
  RenderStats stats;
  Image image = render_sort_last(renderers, owner, camera, settings, t, &stats);
  stats.table_ms = r.stats.table_ms;
  stats.table_rebuilt = r.stats.table_rebuilt;
  r.stats = stats;
  return image;
}

void Renderer::begin_march(const Camera& camera, const RenderSettings& settings,
                           const RenderTuning& tuning, const std::vector<int>& bricks) {
  auto& r = *impl_;
  r.marching.reset();
  auto f = std::make_unique<detail::Frame>();
  r.prepare(*f, camera, settings, tuning, &bricks);
  r.marching = std::move(f);
  r.marching_bricks = bricks;
}

void Renderer::march(RayStates& states, const std::vector<int>& bricks) {
  auto& r = *impl_;
  if (!r.marching) throw Error("Renderer::march: no frame begun (begin_march)");
  detail::Frame& f = *r.marching;
  const int width = int(f.params.width), height = int(f.params.height);
  const int columns = states.x1 - states.x0, rows = states.y1 - states.y0;
  if (states.width != width || states.x0 < 0 || states.y0 < 0 || states.x1 > width ||
      states.y1 > height || columns < 0 || rows < 0 ||
      states.data.size() != std::size_t(columns) * std::size_t(rows) * RayStates::kFloats) {
    throw Error("Renderer::march: ray states of pixels [" + std::to_string(states.x0) + ", " +
                std::to_string(states.x1) + ") x [" + std::to_string(states.y0) + ", " +
                std::to_string(states.y1) + ") do not fit a " + std::to_string(width) + "x" +
                std::to_string(height) + " image");
  }
  const std::vector<int>& wanted = bricks.empty() ? r.marching_bricks : bricks;
  for (int b : wanted) {
    if (std::find(r.marching_bricks.begin(), r.marching_bricks.end(), b) ==
        r.marching_bricks.end()) {
      throw Error("Renderer::march: brick " + std::to_string(b) + " is not one begin_march set up");
    }
  }
  // `wanted` in the frame's visibility order.
  std::vector<int> mine;
  for (int b : f.order) {
    if (std::find(wanted.begin(), wanted.end(), b) != wanted.end()) mine.push_back(b);
  }
  const std::uint64_t before = ray_samples(states);
  f.passes.clear();
  if (columns > 0 && rows > 0) {
    // The piece's rows of the carry buffer (laid out as the image).
    constexpr std::size_t kPixel = RayStates::kFloats * sizeof(float);
    const std::array<std::size_t, 3> at = {std::size_t(states.x0) * kPixel,
                                           std::size_t(states.y0), 0};
    const std::array<std::size_t, 3> region = {std::size_t(columns) * kPixel, std::size_t(rows),
                                               1};
    const std::size_t pitch = std::size_t(width) * kPixel;
    detail::cl_call("clEnqueueWriteBufferRect (ray states)", [&] {
      return r.dev->queue.enqueueWriteBufferRect(r.carry_buffer, CL_FALSE, at, {0, 0, 0}, region,
                                                 pitch, 0, region[0], 0, states.data.data());
    });
    r.run_passes(f, mine, states.x0, states.y0, states.x1, states.y1);
    detail::cl_call("clEnqueueReadBufferRect (ray states)", [&] {
      return r.dev->queue.enqueueReadBufferRect(r.carry_buffer, CL_TRUE, at, {0, 0, 0}, region,
                                                pitch, 0, region[0], 0, states.data.data());
    });
  }
  r.finish_stats(f);
  r.stats.table_ms = 0.0;
  r.stats.table_rebuilt = false;
  r.stats.samples = ray_samples(states) - before;
}

}  // namespace clrender
