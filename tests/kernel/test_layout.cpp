// The parameter block and the rays' carried state must have the same layout
// on the host and the device.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/sort_last.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <string>
#include <vector>

#include "brick_cases.hpp"
#include "cl/device_impl.hpp"
#include "cl/kernel_args.hpp"
#include "device_fixture.hpp"
#include "image_compare.hpp"
#include "render/kernel_params.hpp"

using namespace clrender;

// Every field of CLR_RENDER_PARAMS_FIELDS, in its order.
struct Field {
  const char* name;
  std::size_t offset;
};
#define CLR_HOST_OFFSET(type, name) Field{#name, offsetof(detail::RenderParams, name)},
const Field kFields[] = {CLR_RENDER_PARAMS_FIELDS(CLR_HOST_OFFSET)};
#undef CLR_HOST_OFFSET

namespace {
// The `count` ints a report kernel of layout.cl writes.
std::vector<cl_int> device_report(const char* kernel_name, std::size_t count) {
  auto& dev = test::shared_device().impl();
  const cl::Program& program = dev.programs.get("layout.cl", "");
  cl::Kernel kernel(program, kernel_name);
  cl::Buffer out(dev.context, CL_MEM_WRITE_ONLY, count * sizeof(cl_int));
  kernel.setArg(0, out);
  dev.queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(1));
  std::vector<cl_int> v(count);
  dev.queue.enqueueReadBuffer(out, CL_TRUE, 0, v.size() * sizeof(cl_int), v.data());
  return v;
}
}  // namespace

TEST(KernelLayout, RenderParamsMatchesTheHost) {
  const std::vector<cl_int> v = device_report("render_params_layout", 1 + std::size(kFields));
  EXPECT_EQ(v[0], int(sizeof(detail::RenderParams)));
  EXPECT_GE(std::size(kFields), 23u);  // the list as of this test
  for (std::size_t i = 0; i < std::size(kFields); ++i) {
    EXPECT_EQ(v[i + 1], int(kFields[i].offset)) << kFields[i].name;
  }
}

namespace {
// Every slot of CLR_RAY_STATE_FIELDS, in its order, as the host sees it:
// index, kind and the bits of a fresh ray's float there.
struct Slot {
  const char* name;
  int index, kind;
  std::int32_t fresh_bits;
};
std::int32_t fresh_bits(int kind, float fresh) {
  if (kind == CLR_RAY_KIND_BITS) return std::int32_t(fresh);
  std::int32_t bits;
  std::memcpy(&bits, &fresh, sizeof(bits));
  return bits;
}
// Equal bits, or two NaNs (devices spell NAN differently).
bool same_fresh(std::int32_t a, std::int32_t b) {
  float fa, fb;
  std::memcpy(&fa, &a, sizeof(fa));
  std::memcpy(&fb, &b, sizeof(fb));
  return a == b || (std::isnan(fa) && std::isnan(fb));
}
#define CLR_HOST_SLOT(slot, member, kind, fresh)                                      \
  Slot{#slot, detail::CLR_RAY_##slot, CLR_RAY_KIND_##kind,                            \
       fresh_bits(CLR_RAY_KIND_##kind, fresh)},
const Slot kSlots[] = {CLR_RAY_STATE_FIELDS(CLR_HOST_SLOT)};
#undef CLR_HOST_SLOT
}  // namespace

// The device's report of the list (layout.cl) equals the host's, and the
// host's fresh state (fresh_ray_states) holds what the list says.
TEST(KernelLayout, RayStateMatchesTheHost) {
  const std::vector<cl_int> v = device_report("ray_state_layout", 2 + 3 * std::size(kSlots));
  EXPECT_EQ(v[0], int(RayStates::kFloats));
  EXPECT_EQ(v[1], int(std::size(kSlots)));
  EXPECT_GE(std::size(kSlots), 13u);  // the list as of this test
  const RayStates fresh = fresh_ray_states(1, {0, 0, 1, 1, {}});
  ASSERT_EQ(fresh.data.size(), RayStates::kFloats);
  for (std::size_t i = 0; i < std::size(kSlots); ++i) {
    const Slot& s = kSlots[i];
    EXPECT_EQ(v[2 + 3 * i], s.index) << s.name;
    EXPECT_EQ(v[3 + 3 * i], s.kind) << s.name;
    EXPECT_TRUE(same_fresh(v[4 + 3 * i], s.fresh_bits)) << s.name;
    std::int32_t bits;
    std::memcpy(&bits, &fresh.data[std::size_t(s.index)], sizeof(bits));
    EXPECT_TRUE(same_fresh(bits, s.fresh_bits)) << s.name << ": fresh_ray_states";
  }
}

// The slots the ray-march kernel writes and reads are the ones the host
// reads: a frame marched brick by brick through Renderer::march, the state
// read back and handed on after every brick (the kernel loading what it
// stored), holds exactly render()'s image of the same bricks in the image's
// slots and its sample count in COUNT, which grows from brick to brick.
// Blend max reads the carried value, composite the carried depth crossing
// and opacity.
TEST(KernelLayout, RayMarchKeepsItsStateInTheHostsSlots) {
  using namespace clrender::test_bricks;
  const Volume volume = coulomb_uint16({0.025, 0.03, 0.02});
  for (const Blend blend : {Blend::Composite, Blend::Max}) {
    SCOPED_TRACE(blend == Blend::Max ? "blend max" : "composite");
    Renderer renderer(test::shared_device());
    renderer.set_volume(volume);
    renderer.set_transfer_function(transfer_function(volume, true, true));
    RenderSettings settings;
    settings.width = 24;
    settings.height = 20;
    settings.blend = blend;
    settings.depth_threshold = 0.05;
    const Camera camera = view_camera(Projection::Perspective, 40.0, 25.0);
    RenderTuning tuning;
    tuning.bricks = {1, 2, 2};
    const Image image = renderer.render(camera, settings, tuning);
    const std::uint64_t samples = renderer.last_stats().samples;
    ASSERT_GT(test::max_alpha(image), 0.05);
    const SortLastPlan plan = plan_sort_last(volume, camera, settings, tuning.bricks);
    ASSERT_EQ(plan.pieces.size(), 1u);
    renderer.begin_march(camera, settings, tuning, plan.order);
    RayStates states = fresh_ray_states(settings.width, plan.pieces[0]);
    // A ray's sample count only grows from brick to brick (COUNT is carried).
    const auto count = [&](std::size_t p) {
      std::uint32_t c;
      std::memcpy(&c, &states.data[p * RayStates::kFloats + detail::CLR_RAY_COUNT], sizeof(c));
      return c;
    };
    std::vector<std::uint32_t> counts(image.depth.size(), 0);
    for (int b : plan.order) {
      renderer.march(states, {b});
      for (std::size_t p = 0; p < counts.size(); ++p) {
        EXPECT_GE(count(p), counts[p]) << p << " after brick " << b;
        counts[p] = count(p);
      }
    }
    EXPECT_EQ(ray_samples(states), samples);
    int hits = 0;
    for (std::size_t p = 0; p < image.depth.size(); ++p) {
      const float* q = &states.data[p * RayStates::kFloats];
      for (int c = 0; c < 4; ++c) EXPECT_EQ(q[c], image.rgba[4 * p + std::size_t(c)]) << p;
      const float depth = q[RayStates::kDepth];
      EXPECT_TRUE(depth == image.depth[p]) << p << ": depth " << depth << ", " << image.depth[p];
      hits += std::isfinite(depth);
      if (blend == Blend::Max) {
        const float value = q[RayStates::kValue];
        EXPECT_TRUE(value == image.value[p] || (std::isnan(value) && std::isnan(image.value[p])))
            << p << ": value " << value << ", " << image.value[p];
      }
    }
    EXPECT_GT(hits, 20);
  }
}

// The ray-march kernel's arguments are bound by name: every name the host
// sets exists in the signature, and a name that does not is refused.
TEST(KernelArgs, RaymarchArgumentsBindByName) {
  auto& dev = test::shared_device().impl();
  const cl::Program& program =
      dev.programs.get("raymarch.cl", "-DCLR_FIELD=0 -DCLR_VOXEL_T=float -DCLR_VOXEL_KIND=3");
  cl::Kernel kernel(program, "raymarch");
  detail::KernelArgs args(kernel);
  const std::vector<std::string> expected = {
      "params", "volume", "tf",   "table", "iso",    "iso_count", "lights",
      "skip",   "cell_range", "clip", "image", "values", "depths",   "sample_counts", "carry"};
  EXPECT_EQ(args.names(), expected);
  EXPECT_THROW(args.set("no_such_argument", cl_int(0)), Error);
  args.set("iso_count", cl_int(0));
  try {
    args.check_complete();
    FAIL() << "expected Error for the unset arguments";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("params"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("iso_count"), std::string::npos) << e.what();
  }
}

TEST(KernelBuild, FailureCarriesProgramOptionsAndLog) {
  auto& dev = test::shared_device().impl();
  try {
    dev.programs.get("raymarch.cl", "-DCLR_FIELD=0 -DCLR_VOXEL_T=no_such_type");
    FAIL() << "expected BuildError";
  } catch (const BuildError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("raymarch.cl"), std::string::npos) << m;
    EXPECT_NE(m.find("no_such_type"), std::string::npos) << m;
    EXPECT_NE(m.find("CL_BUILD_PROGRAM_FAILURE"), std::string::npos) << m;
    // The log names the real file, thanks to #line.
    EXPECT_NE(m.find("sampling.clh"), std::string::npos) << m;
  }
}
