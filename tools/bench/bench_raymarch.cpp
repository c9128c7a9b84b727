// Kernel microbenchmarks: ray marching timed from OpenCL profiling events
// (the renderer's RenderStats) after a warm-up, rates in samples per second.
//   clrender_bench --benchmark_out=bench.json --benchmark_out_format=json
// CLRENDER_BENCH_SIZE=WxH overrides the image size (default 512x512).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <clrender/renderer.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <glm/geometric.hpp>
#include <map>
#include <memory>
#include <thread>

#include "native_march.hpp"
#include "render/kernel_params.hpp"

using namespace clrender;

namespace {

Device& device() {
  static Device d;
  return d;
}

// Marschner–Lobb sampled onto an n^3 grid, stored as `type`.
const Volume& volume(int n, VoxelType type) {
  static std::map<std::pair<int, VoxelType>, std::unique_ptr<Volume>> cache;
  auto& slot = cache[{n, type}];
  if (!slot) {
    const Volume f = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, n);
    if (type == VoxelType::Float32) {
      slot = std::make_unique<Volume>(f);
    } else {
      const double lo = f.value_min(), hi = f.value_max();
      const double top = type == VoxelType::UInt8 ? 255.0 : 65535.0;
      std::vector<std::byte> bytes(f.voxel_count() * voxel_size(type));
      std::size_t idx = 0;
      for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i, ++idx) {
            const double q = (f.voxel(i, j, k) - lo) / (hi - lo) * top + 0.5;
            if (type == VoxelType::UInt8) {
              bytes[idx] = std::byte(std::uint8_t(q));
            } else if (type == VoxelType::Int16) {
              const std::int16_t v = std::int16_t(std::int32_t(q) - 32768);
              std::memcpy(&bytes[idx * 2], &v, 2);
            } else {
              const std::uint16_t v = std::uint16_t(q);
              std::memcpy(&bytes[idx * 2], &v, 2);
            }
          }
      slot = std::make_unique<Volume>(f.dims(), f.spacing(), f.origin(), type, std::move(bytes));
    }
  }
  return *slot;
}

// CPU time of the whole process (PoCL's worker threads included), in ms:
// on a shared machine it varies less than the kernels' wall time.
double process_cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return (u.ru_utime.tv_sec + u.ru_stime.tv_sec) * 1e3 +
         (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-3;
}

void image_size(RenderSettings& s) {
  s.width = s.height = 512;
  if (const char* e = std::getenv("CLRENDER_BENCH_SIZE"))
    std::sscanf(e, "%dx%d", &s.width, &s.height);
}

// A narrow shell around the isovalue 0.5 with a soft tail: the scene of the
// paper's Figure 8 and of the VTK comparison.
TransferFunction bench_tf() {
  return TransferFunction({{0.0, {0.9, 0.9, 0.9}}, {1.0, {1.0, 0.5, 0.2}}},
                          {{0.0, 0.0}, {0.4, 0.0}, {0.5, 20.0}, {0.6, 0.0}, {1.0, 0.0}});
}

struct Variant {
  Integral integral;
  Classification classification;
  VoxelType type;
  FieldEvaluation eval = FieldEvaluation::Grid;
  bool standard_always_3d = false;
  Shading shading = Shading::None;
  Silhouette silhouette = Silhouette::Off;
  bool empty_space_skipping = true;
  Blend blend = Blend::Composite;
  /// A clipping plane through the box's centre and a crop box of its
  /// middle 80 % per axis.
  bool clipped = false;
  /// Bricks per axis (RenderTuning::bricks).
  int bricks = 1;
};

void BM_Raymarch(benchmark::State& state, Variant v) {
  const int n = int(state.range(0));
  RenderSettings settings;
  image_size(settings);
  settings.integral = v.integral;
  settings.classification = v.classification;
  settings.field_evaluation = v.eval;
  RenderTuning tuning;
  tuning.standard_always_3d = v.standard_always_3d;
  settings.shading = v.shading;
  settings.silhouette = v.silhouette;
  settings.blend = v.blend;
  tuning.empty_space_skipping = v.empty_space_skipping;
  tuning.bricks = glm::ivec3(v.bricks);
  if (state.range(1) > 0) settings.table_size = int(state.range(1));
  tuning.rays_per_item = int(state.range(2));
  const Integral integral = v.integral;
  const VoxelType type = v.type;
  const FieldEvaluation eval = v.eval;
  (void)integral;
  const Volume vol = eval == FieldEvaluation::Analytic
                         ? Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, n)
                         : volume(n, type);
  if (v.clipped) {
    const glm::dvec3 lo = vol.box_min(), hi = vol.box_max(), centre = 0.5 * (lo + hi);
    const glm::dvec3 normal(1.0, 0.3, 0.2);
    settings.clip_planes = {{normal, glm::dot(normal, centre)}};
    settings.crop = CropBox{lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)};
  }
  Renderer renderer(device());
  renderer.set_volume(vol);
  renderer.set_transfer_function(bench_tf());
  Camera camera;
  camera.azimuth_deg = 30.0;
  camera.elevation_deg = 20.0;
  renderer.render(camera, settings, tuning);  // warm-up: program build, uploads
  std::uint64_t samples = 0;
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    renderer.render(camera, settings, tuning);
    state.SetIterationTime(renderer.last_stats().kernel_ms * 1e-3);
    samples += renderer.last_stats().samples;
  }
  const double cpu_ms = process_cpu_ms() - cpu0;
  state.SetItemsProcessed(std::int64_t(samples));
  // Samples per CPU-second, all cores together: comparable across variants
  // of one run even when other processes share the machine.
  state.counters["samples_per_cpu_s"] = double(samples) / (cpu_ms * 1e-3);
  state.counters["rays"] = double(settings.width) * settings.height;
  state.counters["samples_per_frame"] = double(samples) / double(state.iterations());
  state.SetLabel(device().info().device_name);
}

// The native reference loop (native_march.hpp) on the scene of
// post_scale_invariant_uint16_no_skip, all cores; wall time per frame. Its
// image is checked against the kernel's (counter max_diff_vs_kernel: 9e-3
// at 256^3, where both are about 1e-2 from the double-precision reference;
// 0.048 at 128^3, at one pixel whose sample falls exactly on a cell face:
// the trilinear gradient jumps there, 4.7x in y, and the two codes' rounding
// (the kernel fuses multiply-adds) picks different sides. The reference
// picks the native loop's side).
void BM_NativeReference(benchmark::State& state) {
  const int n = int(state.range(0));
  RenderSettings settings;
  image_size(settings);
  settings.classification = Classification::Post;
  RenderTuning tuning;
  tuning.empty_space_skipping = false;  // the native loop marches every segment
  const Volume& vol = volume(n, VoxelType::UInt16);
  const TransferFunction tf = bench_tf();
  Camera camera;
  camera.azimuth_deg = 30.0;
  camera.elevation_deg = 20.0;
  const detail::RenderParams params = detail::make_render_params(vol, tf, camera, settings, tuning);
  const std::vector<detail::Float4> table = detail::resample_transfer_function(
      detail::effective_transfer_function(tf, vol, settings), tuning.tf_table_size);
  const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
  bench::NativeResult result;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    result = bench::native_march(vol, params, table, threads);
    samples += result.samples;
  }
  state.SetItemsProcessed(std::int64_t(samples));
  state.counters["samples_per_frame"] = double(samples) / double(state.iterations());
  state.counters["threads"] = threads;
  Renderer renderer(device());
  renderer.set_volume(vol);
  renderer.set_transfer_function(tf);
  const Image kernel = renderer.render(camera, settings, tuning);
  double max_diff = 0.0;
  for (std::size_t i = 0; i < result.rgba.size(); ++i)
    max_diff = std::max(max_diff, double(std::fabs(result.rgba[i] - kernel.rgba[i])));
  state.counters["max_diff_vs_kernel"] = max_diff;
}
BENCHMARK(BM_NativeReference)
    ->ArgName("n")
    ->Arg(128)
    ->Arg(256)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

// The scene of tools/bench/vtk_compare.py (VTK 9.1's CPU ray caster):
// Marschner-Lobb 128^3 uint16, 512x512, half-voxel step, the narrow shell
// around 0.5, the default camera. Whole frames in wall time (render() with
// its read-back), as VTK's Render() is timed.
void BM_VtkScene(benchmark::State& state, Integral integral, Classification classification) {
  RenderSettings settings;
  image_size(settings);
  settings.integral = integral;
  settings.classification = classification;
  Renderer renderer(device());
  renderer.set_volume(volume(128, VoxelType::UInt16));
  renderer.set_transfer_function(bench_tf());
  const Camera camera;
  renderer.render(camera, settings);  // warm-up
  for (auto _ : state) renderer.render(camera, settings);
  state.counters["kernel_ms"] = renderer.last_stats().kernel_ms;
}
BENCHMARK_CAPTURE(BM_VtkScene, post_scale_invariant, Integral::ScaleInvariant, Classification::Post)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_VtkScene, pre_scale_invariant, Integral::ScaleInvariant,
                  Classification::Preintegrated)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_VtkScene, post_standard, Integral::Standard, Classification::Post)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Table construction alone, from the kernels' profiling events.
void BM_Table(benchmark::State& state, Integral integral, int depth) {
  const int n = int(state.range(0));
  RenderSettings settings;
  settings.width = settings.height = 1;
  settings.integral = integral;
  settings.table_size = n;
  settings.table_depth = std::max(depth, 2);
  Renderer renderer(device());
  renderer.set_volume(volume(32, VoxelType::Float32));
  Camera camera;
  double step = 0.5;
  std::int64_t entries = 0;
  for (auto _ : state) {
    // A new step forces a standard rebuild; a new transfer function forces both.
    renderer.set_transfer_function(bench_tf());
    settings.step_voxels = (step += 1e-3);
    renderer.render(camera, settings);
    state.SetIterationTime(renderer.last_stats().table_ms * 1e-3);
    entries += std::int64_t(n) * n * (integral == Integral::Standard ? settings.table_depth : 1);
  }
  state.SetItemsProcessed(entries);
}

}  // namespace

constexpr auto SI = Integral::ScaleInvariant;
constexpr auto STD = Integral::Standard;
constexpr auto POST = Classification::Post;
constexpr auto PRE = Classification::Preintegrated;

// Names carry every parameter: classification, integral, voxel type, then
// what differs from the default (unshaded, no silhouettes, grid, skipping).
std::string variant_name(const Variant& v) {
  std::string name = v.classification == POST ? "post_" : "pre_";
  name += v.integral == SI ? "scale_invariant" : "standard";
  if (v.integral == STD && v.classification == PRE) name += v.standard_always_3d ? "_3d" : "_2d";
  name += std::string("_") + to_string(v.type);
  if (v.eval == FieldEvaluation::Analytic) name += "_analytic";
  if (v.shading != Shading::None) name += std::string("_") + to_string(v.shading);
  if (v.silhouette != Silhouette::Off)
    name += std::string("_silhouette_") + to_string(v.silhouette);
  if (!v.empty_space_skipping) name += "_no_skip";
  if (v.blend != Blend::Composite) name += std::string("_blend_") + to_string(v.blend);
  if (v.clipped) name += "_clipped";
  if (v.bricks > 1) name += "_bricks" + std::to_string(v.bricks);
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

// Arguments: volume size n^3, table size (0: default), rays per work-item
// (0: the device's default; 1: one scalar ray per work-item).
void add_raymarch(const Variant& v, const std::vector<std::vector<std::int64_t>>& args) {
  benchmark::RegisterBenchmark(("BM_Raymarch/" + variant_name(v)).c_str(), BM_Raymarch, v)
      ->ArgNames({"n", "table", "lanes"})
      ->ArgsProduct(args)
      ->UseManualTime()
      ->Unit(benchmark::kMillisecond)
      ->MinTime(1.0);
}

void register_raymarch_benchmarks() {
  using V = VoxelType;
  const auto GRID = FieldEvaluation::Grid;
  // The headline variants at every size, one ray and the device's lanes.
  for (Variant v : {Variant{SI, POST, V::UInt16}, Variant{SI, PRE, V::UInt16}})
    add_raymarch(v, {{128, 256, 512}, {0}, {1, 0}});
  // Every lane width on the same scene (0 above is the device's choice).
  for (Variant v : {Variant{SI, POST, V::UInt16}, Variant{SI, PRE, V::UInt16}})
    add_raymarch(v, {{256}, {0}, {4, 8, 16}});
  add_raymarch({SI, PRE, V::UInt16}, {{256}, {1024}, {1, 0}});
  // Without empty-space skipping: the work of the native reference loop.
  add_raymarch({SI, POST, V::UInt16, GRID, false, Shading::None, Silhouette::Off, false},
               {{128, 256}, {0}, {1, 0}});
  // Voxel types, and the closed-form field evaluated in the kernel.
  for (V t : {V::UInt8, V::Int16, V::Float32}) {
    add_raymarch({SI, POST, t}, {{256}, {0}, {0}});
    add_raymarch({SI, PRE, t}, {{256}, {0}, {0}});
  }
  add_raymarch({SI, POST, V::Float32, FieldEvaluation::Analytic}, {{128}, {0}, {1, 0}});
  // Every integral x classification x shading x silhouette (silhouettes are
  // scale-invariant only), 256^3 uint16.
  const Shading shadings[] = {Shading::None, Shading::Phong, Shading::Transmissive,
                              Shading::TransmissiveDiffuse};
  for (Integral integral : {SI, STD})
    for (Classification c : {POST, PRE})
      for (Shading sh : shadings)
        for (Silhouette sil : {Silhouette::Off, Silhouette::Exact, Silhouette::Approx}) {
          if (integral == STD && sil != Silhouette::Off) continue;
          if (sh == Shading::None && sil == Silhouette::Off && integral == SI) continue;  // above
          add_raymarch({integral, c, V::UInt16, GRID, false, sh, sil}, {{256}, {0}, {0}});
        }
  // Blend modes next to composite on the same scene (BM_Raymarch/
  // pre_scale_invariant_uint16 and post_scale_invariant_uint16_no_skip at
  // 128^3 above): two samples per cell piece, no empty-space skipping;
  // compare frame times (their samples are not the composite's). Max and
  // min skip cells that cannot change the extreme; average never skips.
  for (Blend b : {Blend::Max, Blend::Min, Blend::Average}) {
    add_raymarch({SI, PRE, V::UInt16, GRID, false, Shading::None, Silhouette::Off, true, b},
                 {{128}, {0}, {0}});
  }
  // What skipping the cells that cannot raise the maximum saves.
  add_raymarch({SI, PRE, V::UInt16, GRID, false, Shading::None, Silhouette::Off, false, Blend::Max},
               {{128}, {0}, {0}});
  // Clipping (a plane through the centre and a crop box): the frame is
  // shorter; compare samples per second with the unclipped rows.
  for (Variant v : {Variant{SI, PRE, V::UInt16}, Variant{SI, POST, V::UInt16}}) {
    v.clipped = true;
    add_raymarch(v, {{128}, {0}, {0}});
  }
  add_raymarch({SI, PRE, V::UInt16, GRID, false, Shading::None, Silhouette::Off, true, Blend::Max,
                true},
               {{128}, {0}, {0}});
  // Bricks: one pass per brick, the rays' state carried; compare samples
  // per second with the unbricked rows (the pass overhead; at 512^3 also
  // the locality of smaller bricks).
  for (Variant v : {Variant{SI, PRE, V::UInt16}, Variant{SI, POST, V::UInt16}}) {
    v.bricks = 2;
    add_raymarch(v, {{256, 512}, {0}, {0}});
    v.bricks = 4;
    add_raymarch(v, {{512}, {0}, {0}});
  }
  // Standard pre-integration with 3D lookups for every segment (the
  // paper's section 6 comparison against the 2D scale-invariant lookups).
  add_raymarch({STD, PRE, V::UInt16, GRID, true}, {{128, 256}, {0}, {0}});
}

BENCHMARK_CAPTURE(BM_Table, scale_invariant, SI, 1)
    ->ArgName("n")
    ->Arg(256)
    ->Arg(1024)
    ->Arg(4096)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Table, standard_2d, STD, 1)
    ->ArgName("n")
    ->Arg(256)
    ->Arg(1024)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Table, standard_3d_depth16, STD, 16)
    ->ArgName("n")
    ->Arg(256)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  register_raymarch_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
