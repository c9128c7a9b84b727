#include <algorithm>
#include <array>
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <clrender/sort_last.hpp>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>

#include "cl/buffers.hpp"
#include "cl/device_impl.hpp"
#include "cl/kernel_args.hpp"
#include "render/bricks.hpp"
#include "render/device_volume.hpp"
#include "render/frame_buffers.hpp"
#include "render/frame_plan.hpp"
#include "render/kernel_params.hpp"
#include "render/tf_tables.hpp"

namespace clrender {
namespace detail {

// A render's set-up, everything but its passes (RendererImpl::prepare).
struct PreparedFrame {
  RenderParams params;
  FramePlan plan;
  cl::Kernel kernel;
  std::optional<KernelArgs> args;  // of `kernel`: a PreparedFrame is not moved once prepared
  cl::Buffer lights, clip;         // the kernel's arguments need them alive
  std::vector<int> order = {0};    // bricks front to back
  RayFrame frame;
  std::vector<cl::Event> passes;
};

// The renderer's resources, one object each (docs/design.md, "The
// renderer's host objects"), and the pass scheduler over them.
struct RendererImpl {
  DeviceImpl* dev;
  std::unique_ptr<DeviceVolume> volume;  // replaced whole by set_volume
  TfTables tables;
  FrameBuffers buffers;
  cl::Buffer dummy_buffer;  // for the kernel's unused inputs
  RenderStats stats;
  // Sort-last: the frame begin_march set up, and its bricks.
  std::unique_ptr<PreparedFrame> marching;
  std::vector<int> marching_bricks;

  explicit RendererImpl(DeviceImpl& d) : dev(&d), tables(d), buffers(d) {
    const Float4 zero{};
    dummy_buffer = make_buffer(dev->context, &zero, sizeof(zero), "clCreateBuffer (dummy)");
  }

  // Everything a render needs before its passes: tables, buffers, the
  // kernel and its arguments, the bricks' order. `subset`: sort-last
  // (Renderer::march): only these bricks of tuning.bricks are needed here.
  void prepare(PreparedFrame& f, const Camera& camera, const RenderSettings& settings,
               const RenderTuning& tuning, const std::vector<int>* subset) {
    if (!volume) throw Error("Renderer::render: no volume set");
    if (!tables.has_transfer_function()) tables.set(TransferFunction::default_for_volume());
    const Volume& v = volume->volume();
    const TransferFunction& tf = tables.transfer_function();
    f.params = make_render_params(v, tf, camera, settings, tuning);
    f.plan = plan_frame(v, settings, tuning, dev->info, subset);
    const FramePlan& plan = f.plan;
    EffectiveTf effective(tf, v, settings);  // made only if a table is rebuilt
    tables.update(v, settings, tuning, effective, stats);
    const cl::Buffer* skip = nullptr;
    if (plan.skip_cells) {
      const SkipKey key{tables.effective_key(v, settings), settings.table_size,
                        tuning.tf_table_size};
      skip = &volume->skip_distances(key, [&](const MacroGrid& macro) {
        return tables.empty_cells(macro, v, settings, tuning, effective);
      });
    }
    buffers.ensure(plan);
    MarchVariant variant = plan.march;
    variant.skip_empty = compile_skipping(plan, volume->empty_fraction());
    const cl::Buffer* ranges =
        variant.skip_empty && plan.skip_ranges ? &volume->cell_ranges() : nullptr;
    const cl::Buffer* whole = nullptr;
    if (variant.bricked) {
      volume->use_bricks(plan);
    } else {
      whole = &volume->whole(variant.voxel_block);
    }
    const cl::Program& program =
        dev->programs.get("raymarch.cl", raymarch_options(v, settings, tuning, variant));
    f.kernel =
        cl_call("clCreateKernel (raymarch)", [&] { return cl::Kernel(program, "raymarch"); });
    const std::vector<Float4> lights = world_lights(camera, v, settings);
    f.lights = make_buffer(dev->context, lights.data(), lights.size() * sizeof(Float4),
                           "clCreateBuffer (lights)");
    const std::vector<Float4> clip = clip_half_spaces(settings);
    f.clip = clip.empty() ? dummy_buffer
                          : make_buffer(dev->context, clip.data(), clip.size() * sizeof(Float4),
                                        "clCreateBuffer (clip planes)");
    // By the names of kernels/raymarch.cl's signature; unused inputs get a
    // one-element dummy.
    f.args.emplace(f.kernel);
    f.args->set("params", f.params)
        .set("volume", whole ? *whole : dummy_buffer)  // bricks: set per pass
        .set("tf", tables.lookup())
        .set("table", plan.preintegrated ? tables.preintegration() : dummy_buffer)
        .set("iso", tables.isosurfaces())
        .set("iso_count", cl_int(tables.iso_count()))
        .set("lights", f.lights)
        .set("skip", variant.skip_empty && skip ? *skip : dummy_buffer)
        .set("cell_range", ranges ? *ranges : dummy_buffer)
        .set("clip", f.clip)
        .set("image", buffers.image())
        .set("values", plan.blend ? buffers.values() : dummy_buffer)
        .set("depths", buffers.depth())
        .set("sample_counts", buffers.counts())
        .set("carry", variant.bricked ? buffers.carry() : dummy_buffer)
        .check_complete();
    // One pass, or one per brick in an order every ray meets them in.
    f.frame =
        make_ray_frame(camera, v.box_min(), v.box_max(), double(settings.width) / settings.height);
    if (variant.bricked) f.order = frame_order(v, f.frame, volume->bricks(), plan.grid);
  }

  // The passes of `which` (bricks, in order; {0} unbricked) over the
  // pixels [x0, x1) x [y0, y1) (whole blocks of 8 x 8 lane tiles but at the
  // image's far edges: sort_last.hpp's pieces).
  void run_passes(PreparedFrame& f, const std::vector<int>& which, int x0, int y0, int x1, int y1) {
    const int width = int(f.params.width), height = int(f.params.height);
    cl::Buffer streamed;  // streaming: the current pass's brick (alive until enqueued)
    const FramePlan& plan = f.plan;
    for (int index : which) {
      if (plan.march.bricked) {
        const Brick& b = volume->bricks()[std::size_t(index)];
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
        if (plan.streaming) {
          dev->queue.finish();  // the previous pass is done with its brick
          streamed = volume->upload_brick(b);
        }
        f.args->set("params", p)
            .set("volume", plan.streaming ? streamed : volume->brick_buffer(std::size_t(index)));
      }
      // Tiles of pixels: all of them unbricked, else only those whose rays
      // can meet the brick (the others' state stays as it is in `carry`).
      const Tile tile = plan.tile;
      int tx0 = x0 / tile.width, ty0 = y0 / tile.height;
      int tx1 = (x1 + tile.width - 1) / tile.width;
      int ty1 = (y1 + tile.height - 1) / tile.height;
      if (plan.march.bricked) {
        const PixelRect px = brick_rect(volume->volume(), f.frame,
                                        volume->bricks()[std::size_t(index)], width, height);
        if (px.x1 <= px.x0 || px.y1 <= px.y0) continue;
        // In whole blocks of 8 x 8 tiles: PoCL picks the work-group size
        // from the global size, and for sizes with no such factor took tiny
        // groups, which made each pass cost nearly a whole frame.
        constexpr int kBlock = 8;
        tx0 = std::max(tx0, px.x0 / tile.width / kBlock * kBlock);
        tx1 = std::min(tx1, ((px.x1 + tile.width - 1) / tile.width + kBlock - 1) / kBlock * kBlock);
        ty0 = std::max(ty0, px.y0 / tile.height / kBlock * kBlock);
        ty1 =
            std::min(ty1, ((px.y1 + tile.height - 1) / tile.height + kBlock - 1) / kBlock * kBlock);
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
  void finish_stats(const PreparedFrame& f) {
    dev->queue.finish();
    stats.kernel_ms = 0.0;
    for (const cl::Event& e : f.passes) stats.kernel_ms += event_ms(e);
    stats.bricks = f.plan.grid;
    stats.voxel_layout = f.plan.march.voxel_block > 0 ? VoxelLayout::Blocked : VoxelLayout::Linear;
    stats.samples = 0;
  }
};

}  // namespace detail

Renderer::Renderer(Device& device) : impl_(std::make_unique<detail::RendererImpl>(device.impl())) {}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::set_volume(const Volume& volume) {
  auto& r = *impl_;
  // The previous volume's device copy goes whole (and first, so the two
  // are never held at once); the new one uploads at the first render.
  r.marching.reset();
  r.volume.reset();
  r.volume = std::make_unique<detail::DeviceVolume>(*r.dev, volume);
}

void Renderer::set_transfer_function(const TransferFunction& tf) {
  impl_->marching.reset();
  impl_->tables.set(tf);
}

const RenderStats& Renderer::last_stats() const { return impl_->stats; }

const Volume* Renderer::volume() const {
  return impl_->volume ? &impl_->volume->volume() : nullptr;
}

Image Renderer::render(const Camera& camera, const RenderSettings& settings,
                       const RenderTuning& tuning) {
  auto& r = *impl_;
  r.marching.reset();       // its arguments may name buffers this render replaces
  detail::PreparedFrame f;  // not moved: its `args` refer to its kernel
  r.prepare(f, camera, settings, tuning, nullptr);
  const detail::FramePlan& plan = f.plan;
  const std::size_t pixels = plan.pixels;
  if (plan.march.bricked) {
    // Every ray's fresh state, and the outputs of a ray that meets no brick
    // (a miss): each pass then runs only over the pixels its brick can
    // reach. (A full first pass instead left one of PoCL's threads idle
    // where bricks split the screen into halves of unequal work.)
    r.buffers.fill_start(pixels, plan.blend);
  }
  r.run_passes(f, f.order, 0, 0, settings.width, settings.height);
  Image image(settings.width, settings.height);
  std::vector<cl_uint> counts(pixels);
  cl::CommandQueue& queue = r.dev->queue;
  detail::cl_call("clEnqueueReadBuffer (image)", [&] {
    queue.enqueueReadBuffer(r.buffers.image(), CL_TRUE, 0, pixels * sizeof(detail::Float4),
                            image.rgba.data());
    image.depth.resize(pixels);
    queue.enqueueReadBuffer(r.buffers.depth(), CL_TRUE, 0, pixels * sizeof(cl_float),
                            image.depth.data());
    if (plan.blend) {
      image.value.resize(pixels);
      queue.enqueueReadBuffer(r.buffers.values(), CL_TRUE, 0, pixels * sizeof(cl_float),
                              image.value.data());
    }
    return queue.enqueueReadBuffer(r.buffers.counts(), CL_TRUE, 0, pixels * sizeof(cl_uint),
                                   counts.data());
  });
  r.finish_stats(f);
  for (cl_uint c : counts) r.stats.samples += c;
  return image;
}

void Renderer::begin_march(const Camera& camera, const RenderSettings& settings,
                           const RenderTuning& tuning, const std::vector<int>& bricks) {
  auto& r = *impl_;
  r.marching.reset();
  auto f = std::make_unique<detail::PreparedFrame>();
  r.prepare(*f, camera, settings, tuning, &bricks);
  r.marching = std::move(f);
  r.marching_bricks = bricks;
}

void Renderer::march(RayStates& states, const std::vector<int>& bricks) {
  auto& r = *impl_;
  if (!r.marching) throw Error("Renderer::march: no frame begun (begin_march)");
  detail::PreparedFrame& f = *r.marching;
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
    const std::array<std::size_t, 3> at = {std::size_t(states.x0) * kPixel, std::size_t(states.y0),
                                           0};
    const std::array<std::size_t, 3> region = {std::size_t(columns) * kPixel, std::size_t(rows), 1};
    const std::size_t pitch = std::size_t(width) * kPixel;
    detail::cl_call("clEnqueueWriteBufferRect (ray states)", [&] {
      return r.dev->queue.enqueueWriteBufferRect(r.buffers.carry(), CL_FALSE, at, {0, 0, 0}, region,
                                                 pitch, 0, region[0], 0, states.data.data());
    });
    r.run_passes(f, mine, states.x0, states.y0, states.x1, states.y1);
    detail::cl_call("clEnqueueReadBufferRect (ray states)", [&] {
      return r.dev->queue.enqueueReadBufferRect(r.buffers.carry(), CL_TRUE, at, {0, 0, 0}, region,
                                                pitch, 0, region[0], 0, states.data.data());
    });
  }
  r.finish_stats(f);
  r.stats.table_ms = 0.0;
  r.stats.table_rebuilt = false;
  r.stats.samples = ray_samples(states) - before;
}

}  // namespace clrender
