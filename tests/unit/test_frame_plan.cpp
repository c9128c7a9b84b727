// The renderer's plan of a frame (host/render/frame_plan.hpp) without a
// device: whole or in bricks, streaming, the voxel layout, lanes, prefetch
// and empty-space skipping, decided from the volume, the settings, the
// tuning and an invented DeviceInfo.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/field.hpp>
#include <clrender/volume.hpp>
#include <cstddef>
#include <string>
#include <vector>

#include "render/frame_plan.hpp"
#include "render/voxel_layout.hpp"

using namespace clrender;
using detail::FramePlan;
using detail::plan_frame;

namespace {

constexpr unsigned long long kMiB = 1ull << 20;
constexpr unsigned long long kGiB = 1ull << 30;

DeviceInfo device(DeviceType type, unsigned long long max_alloc = 4 * kGiB,
                  unsigned long long global = 16 * kGiB) {
  DeviceInfo d{};
  d.device_name = "Invented Device";
  d.type = type;
  d.max_alloc_bytes = max_alloc;
  d.global_mem_bytes = global;
  d.compute_units = 8;
  return d;
}

// 65^3 float32 voxels (1.0 MiB): a small volume, of 2^3 blocks in the
// blocked layout.
const Volume& small_volume() {
  static const Volume v = [] {
    const glm::ivec3 n(65);
    std::vector<float> values(std::size_t(n.x) * n.y * n.z);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = float(i % 97) / 96.0f;
    return Volume::from_floats(n, glm::dvec3(1.0), glm::dvec3(0.0), values);
  }();
  return v;
}

// 256 x 256 x 1024 uint8 voxels: 64 MiB, where CPUs start to prefetch.
const Volume& large_volume() {
  static const Volume v(glm::ivec3(256, 256, 1024), glm::dvec3(1.0), glm::dvec3(0.0),
                        VoxelType::UInt8, std::vector<std::byte>(std::size_t(64) << 20));
  return v;
}

RenderSettings settings(Blend blend = Blend::Composite) {
  RenderSettings s;
  s.width = 64;
  s.height = 48;
  s.blend = blend;
  return s;
}

// A closed-form field, and settings that evaluate it (no voxels read).
const Volume& coulomb_field() {
  static const Volume v = Volume::from_field(ProceduralField{FieldKind::Coulomb}, 17);
  return v;
}

RenderSettings analytic_settings() {
  RenderSettings s = settings();
  s.field_evaluation = FieldEvaluation::Analytic;
  return s;
}

std::size_t count_of(const FramePlan& plan, const std::string& what) {
  std::size_t n = 0;
  for (const detail::Allocation& a : plan.buffers) n += what == a.what;
  return n;
}

}  // namespace

TEST(FramePlan, SmallVolumeIsOneLinearPassWithTheDevicesLanes) {
  const FramePlan cpu = plan_frame(small_volume(), settings(), {}, device(DeviceType::CPU));
  EXPECT_EQ(cpu.pixels, 64u * 48u);
  EXPECT_EQ(cpu.grid, glm::ivec3(1));
  EXPECT_FALSE(cpu.march.bricked);
  EXPECT_FALSE(cpu.streaming);
  EXPECT_TRUE(cpu.bricks.empty());
  EXPECT_EQ(cpu.march.voxel_block, 0);
  EXPECT_EQ(cpu.march.lanes, 16);
  EXPECT_EQ(cpu.tile.width, 4);
  EXPECT_EQ(cpu.tile.height, 4);
  EXPECT_EQ(cpu.march.prefetch, 0);
  EXPECT_EQ(count_of(cpu, "volume"), 1u);
  EXPECT_EQ(count_of(cpu, "brick carry"), 0u);
  EXPECT_EQ(count_of(cpu, "values"), 0u);
  EXPECT_EQ(count_of(cpu, "pre-integration table"), 1u);

  const FramePlan gpu = plan_frame(small_volume(), settings(), {}, device(DeviceType::GPU));
  EXPECT_FALSE(gpu.march.bricked);
  EXPECT_EQ(gpu.march.lanes, 1);
  EXPECT_EQ(gpu.tile.width, 1);
  EXPECT_EQ(gpu.tile.height, 1);
  EXPECT_EQ(gpu.march.prefetch, 0);
}

TEST(FramePlan, LanesAsAskedOnAnyDevice) {
  for (int lanes : {1, 4, 8, 16}) {
    RenderTuning t;
    t.rays_per_item = lanes;
    for (DeviceType type : {DeviceType::CPU, DeviceType::GPU}) {
      const FramePlan p = plan_frame(small_volume(), settings(), t, device(type));
      EXPECT_EQ(p.march.lanes, lanes);
      EXPECT_EQ(p.tile.width * p.tile.height, lanes);
    }
  }
}

TEST(FramePlan, PrefetchOnCpusFrom64MiBOrAsAsked) {
  EXPECT_EQ(plan_frame(large_volume(), settings(), {}, device(DeviceType::CPU)).march.prefetch, 4);
  EXPECT_EQ(plan_frame(small_volume(), settings(), {}, device(DeviceType::CPU)).march.prefetch, 0);
  EXPECT_EQ(plan_frame(large_volume(), settings(), {}, device(DeviceType::GPU)).march.prefetch, 0);
  RenderTuning t;
  t.prefetch_distance = 2;
  EXPECT_EQ(plan_frame(small_volume(), settings(), t, device(DeviceType::GPU)).march.prefetch, 2);
  t.prefetch_distance = 0;
  EXPECT_EQ(plan_frame(large_volume(), settings(), t, device(DeviceType::CPU)).march.prefetch, 0);
  // A closed-form field reads no voxels: nothing to prefetch.
  const Volume& field = coulomb_field();
  const RenderSettings analytic = analytic_settings();
  t.prefetch_distance = 2;
  EXPECT_EQ(plan_frame(field, analytic, t, device(DeviceType::CPU)).march.prefetch, 0);
}

TEST(FramePlan, BlockedLayoutWhereAskedAndItFits) {
  RenderTuning t;
  t.voxel_layout = VoxelLayout::Blocked;
  const FramePlan p = plan_frame(small_volume(), settings(), t, device(DeviceType::CPU));
  EXPECT_FALSE(p.march.bricked);
  EXPECT_EQ(p.march.voxel_block, detail::kVoxelBlock);
  const std::size_t blocked = detail::device_volume_bytes(small_volume(), detail::kVoxelBlock);
  EXPECT_EQ(blocked, std::size_t(8 * 33 * 33 * 33) * sizeof(float));
  EXPECT_GT(blocked, small_volume().bytes().size());
  ASSERT_FALSE(p.buffers.empty());
  EXPECT_STREQ(p.buffers[0].what, "volume");
  EXPECT_EQ(p.buffers[0].bytes, blocked);

  // Refused: the blocked copy over one allocation (the linear volume fits).
  const DeviceInfo tight = device(DeviceType::GPU, blocked - 1);
  RenderSettings post = settings();
  post.classification = Classification::Post;
  const FramePlan linear = plan_frame(small_volume(), post, t, tight);
  EXPECT_FALSE(linear.march.bricked);
  EXPECT_EQ(linear.march.voxel_block, 0);
  EXPECT_EQ(linear.buffers[0].bytes, small_volume().bytes().size());

  // Refused: a closed-form field reads no voxels.
  const Volume& field = coulomb_field();
  const RenderSettings analytic = analytic_settings();
  EXPECT_EQ(plan_frame(field, analytic, t, device(DeviceType::CPU)).march.voxel_block, 0);

  // Bricks are always linear.
  t.bricks = {2, 1, 1};
  EXPECT_EQ(plan_frame(small_volume(), settings(), t, device(DeviceType::CPU)).march.voxel_block,
            0);
}

TEST(FramePlan, BricksAsAskedAreMarchedOnePassEachWithTheirCarry) {
  RenderTuning t;
  t.bricks = {2, 1, 3};
  const FramePlan p = plan_frame(small_volume(), settings(), t, device(DeviceType::GPU));
  EXPECT_EQ(p.grid, glm::ivec3(2, 1, 3));
  EXPECT_TRUE(p.march.bricked);
  EXPECT_FALSE(p.streaming);
  EXPECT_EQ(p.bricks.size(), 6u);
  EXPECT_EQ(p.ghost, detail::brick_ghost(small_volume(), settings()));
  EXPECT_EQ(count_of(p, "volume brick"), 6u);
  EXPECT_EQ(count_of(p, "brick carry"), 1u);
  EXPECT_EQ(count_of(p, "volume"), 0u);
  // On a CPU, z-slabs are read in place: no buffer of their own.
  t.bricks = {1, 1, 3};
  const FramePlan slabs = plan_frame(small_volume(), settings(), t, device(DeviceType::CPU));
  EXPECT_TRUE(slabs.march.bricked);
  EXPECT_EQ(count_of(slabs, "volume brick"), 0u);
  EXPECT_EQ(count_of(slabs, "brick carry"), 1u);
}

TEST(FramePlan, AVolumeOverOneAllocationIsSplitAsLittleAsThatNeeds) {
  const unsigned long long max_alloc = 16 * kMiB;
  const FramePlan gpu =
      plan_frame(large_volume(), settings(), {}, device(DeviceType::GPU, max_alloc));
  EXPECT_TRUE(gpu.march.bricked);
  EXPECT_GT(gpu.grid.x * gpu.grid.y * gpu.grid.z, 1);
  for (const detail::Brick& b : gpu.bricks) {
    EXPECT_LE(detail::brick_bytes(b, VoxelType::UInt8), max_alloc);
  }
  // One brick fewer along the split axis would not fit.
  EXPECT_EQ(gpu.grid, glm::ivec3(1, 1, 8));
  // On a CPU in z-slabs only, which it reads in place.
  const FramePlan cpu =
      plan_frame(large_volume(), settings(), {}, device(DeviceType::CPU, max_alloc));
  EXPECT_TRUE(cpu.march.bricked);
  EXPECT_EQ(cpu.grid.x, 1);
  EXPECT_EQ(cpu.grid.y, 1);
  EXPECT_GT(cpu.grid.z, 1);
  EXPECT_FALSE(cpu.streaming);
}

TEST(FramePlan, BricksStreamWhenTheDeviceCannotHoldThemAll) {
  // 64 MiB of bricks and the 64 MiB kept free do not fit 96 MiB.
  const FramePlan streamed =
      plan_frame(large_volume(), settings(), {}, device(DeviceType::GPU, 16 * kMiB, 96 * kMiB));
  EXPECT_TRUE(streamed.march.bricked);
  EXPECT_TRUE(streamed.streaming);
  EXPECT_EQ(count_of(streamed, "volume brick"), 1u);  // one at a time
  EXPECT_EQ(count_of(streamed, "brick carry"), 1u);
  EXPECT_FALSE(streamed.bricks.empty());
  // They do fit 256 MiB.
  const FramePlan held =
      plan_frame(large_volume(), settings(), {}, device(DeviceType::GPU, 16 * kMiB, 256 * kMiB));
  EXPECT_TRUE(held.march.bricked);
  EXPECT_FALSE(held.streaming);
  EXPECT_EQ(count_of(held, "volume brick"), held.bricks.size());
  // A CPU reads its slabs in place: nothing to stream.
  EXPECT_FALSE(
      plan_frame(large_volume(), settings(), {}, device(DeviceType::CPU, 16 * kMiB, 96 * kMiB))
          .streaming);
}

TEST(FramePlan, OverTheDevicesMemoryIsRefusedBeforeAnything) {
  EXPECT_THROW(plan_frame(large_volume(), settings(), {}, device(DeviceType::GPU, kGiB, 65 * kMiB)),
               DeviceError);
  EXPECT_THROW(plan_frame(small_volume(), settings(), {}, device(DeviceType::GPU, kGiB, kMiB)),
               DeviceError);
}

TEST(FramePlan, SortLastMarchesTheGridAskedAndNeverStreams) {
  RenderTuning t;
  t.bricks = {2, 2, 1};
  const std::vector<int> mine = {1, 3};
  const FramePlan p = plan_frame(large_volume(), settings(), t,
                                 device(DeviceType::GPU, 4 * kGiB, 96 * kMiB), &mine);
  EXPECT_TRUE(p.march.bricked);
  EXPECT_FALSE(p.streaming);
  EXPECT_EQ(p.grid, glm::ivec3(2, 2, 1));
  EXPECT_EQ(p.bricks.size(), 4u);
  EXPECT_EQ(count_of(p, "volume brick"), 2u);  // only the bricks marched here
  // One brick is still a bricked march (the rays' state comes and goes).
  t.bricks = {1, 1, 1};
  const std::vector<int> one = {0};
  EXPECT_TRUE(
      plan_frame(small_volume(), settings(), t, device(DeviceType::CPU), &one).march.bricked);
  // Of a closed-form field: refused.
  const Volume& field = coulomb_field();
  const RenderSettings analytic = analytic_settings();
  EXPECT_THROW(plan_frame(field, analytic, t, device(DeviceType::CPU), &one), InputError);
}

TEST(FramePlan, APartIsMarchedByItsBricksNotWhole) {
  // Voxels z 0 to 40: brick 0 of two along z with its ghost layer, not brick 1.
  const Volume part = small_volume().crop({glm::ivec3(0), glm::ivec3(65, 65, 41)});
  EXPECT_THROW(plan_frame(part, settings(), {}, device(DeviceType::CPU)), Error);
  RenderTuning t;
  t.bricks = {1, 1, 2};
  const std::vector<int> stored = {0}, missing = {1};
  EXPECT_NO_THROW(plan_frame(part, settings(), t, device(DeviceType::CPU), &stored));
  EXPECT_THROW(plan_frame(part, settings(), t, device(DeviceType::CPU), &missing), Error);
}

TEST(FramePlan, EmptySpaceSkippingByBlendModeAndEmptyFraction) {
  const DeviceInfo cpu = device(DeviceType::CPU);
  const FramePlan composite = plan_frame(small_volume(), settings(), {}, cpu);
  EXPECT_TRUE(composite.skip_cells);
  EXPECT_FALSE(composite.skip_ranges);
  EXPECT_FALSE(detail::compile_skipping(composite, 0.0));
  EXPECT_FALSE(detail::compile_skipping(composite, 0.099));
  EXPECT_TRUE(detail::compile_skipping(composite, 0.1));
  EXPECT_TRUE(detail::compile_skipping(composite, 1.0));
  for (Blend extreme : {Blend::Max, Blend::Min}) {
    const FramePlan p = plan_frame(small_volume(), settings(extreme), {}, cpu);
    EXPECT_FALSE(p.skip_cells);
    EXPECT_TRUE(p.skip_ranges);
    EXPECT_TRUE(p.blend);
    EXPECT_EQ(count_of(p, "values"), 1u);
    EXPECT_TRUE(detail::compile_skipping(p, 0.0));  // no fraction is known: always
  }
  const FramePlan average = plan_frame(small_volume(), settings(Blend::Average), {}, cpu);
  EXPECT_FALSE(average.skip_cells || average.skip_ranges);
  EXPECT_FALSE(detail::compile_skipping(average, 1.0));
  RenderTuning off;
  off.empty_space_skipping = false;
  const FramePlan none = plan_frame(small_volume(), settings(Blend::Max), off, cpu);
  EXPECT_FALSE(none.skip_cells || none.skip_ranges);
  EXPECT_FALSE(detail::compile_skipping(none, 1.0));
  // A closed-form field has no macro-cells.
  const Volume& field = coulomb_field();
  const RenderSettings analytic = analytic_settings();
  const FramePlan closed = plan_frame(field, analytic, {}, cpu);
  EXPECT_FALSE(closed.skip_cells || closed.skip_ranges);
}

TEST(FramePlan, PostClassificationHasNoPreintegrationTable) {
  RenderSettings s = settings();
  s.classification = Classification::Post;
  const FramePlan p = plan_frame(small_volume(), s, {}, device(DeviceType::CPU));
  EXPECT_FALSE(p.preintegrated);
  EXPECT_EQ(count_of(p, "pre-integration table"), 0u);
  EXPECT_EQ(count_of(p, "standard 3D pre-integration table"), 0u);
  s.classification = Classification::Preintegrated;
  s.integral = Integral::Standard;
  const FramePlan standard = plan_frame(small_volume(), s, {}, device(DeviceType::CPU));
  EXPECT_TRUE(standard.preintegrated);
  EXPECT_EQ(count_of(standard, "standard 3D pre-integration table"), 1u);
}
