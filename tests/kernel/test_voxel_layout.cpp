// The blocked voxel layout (RenderTuning::voxel_layout, kernels/sampling.clh
// CLR_VOXEL_BLOCK) and prefetching (RenderTuning::prefetch_distance,
// CLR_PREFETCH) change where voxels are read from and when, never which
// voxels or how they are combined: every image, depth, value and sample
// count must equal the linear, unprefetched render exactly (difference 0),
// in every mode of the brick tests, for every sample type of the sampler's
// loads, on grids whose blocks are partial along every axis.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cstring>
#include <string>
#include <vector>

#include "brick_cases.hpp"
#include "device_fixture.hpp"
#include "image_compare.hpp"
#include "render/voxel_layout.hpp"

using namespace clrender;

namespace {

using namespace clrender::test_bricks;

// `v`'s voxels as `type`, over most of the type's range (uint8, int16 and
// float take the sampler's other load paths than uint16).
Volume as_type(const Volume& v, VoxelType type) {
  const glm::ivec3 n = v.dims();
  std::vector<std::byte> bytes(v.voxel_count() * voxel_size(type));
  const double lo = v.value_min(), hi = v.value_max();
  std::size_t i = 0;
  for (int z = 0; z < n.z; ++z)
    for (int y = 0; y < n.y; ++y)
      for (int x = 0; x < n.x; ++x, ++i) {
        const double t = (v.voxel(x, y, z) - lo) / (hi - lo);
        std::byte* out = bytes.data() + i * voxel_size(type);
        if (type == VoxelType::UInt8) {
          const std::uint8_t q = std::uint8_t(std::lround(250.0 * t));
          std::memcpy(out, &q, 1);
        } else if (type == VoxelType::Int16) {
          const std::int16_t q = std::int16_t(std::lround(-30000.0 + 60000.0 * t));
          std::memcpy(out, &q, 2);
        } else {
          const float q = float(3.5 * t - 1.0);
          std::memcpy(out, &q, 4);
        }
      }
  return Volume(n, v.spacing(), v.origin(), type, std::move(bytes));
}

Image render_as(Renderer& renderer, const Camera& camera, const RenderSettings& settings,
                VoxelLayout layout, int prefetch, glm::ivec3 bricks = glm::ivec3(1)) {
  RenderTuning tuning;
  tuning.voxel_layout = layout;
  tuning.prefetch_distance = prefetch;
  tuning.bricks = bricks;
  return renderer.render(camera, settings, tuning);
}

// A renderer of `volume` with the brick tests' transfer function and
// isosurfaces, and small settings.
Renderer isosurface_renderer(const Volume& volume) {
  return test::make_renderer(volume, transfer_function(volume, true));
}
RenderSettings small_settings() {
  RenderSettings settings;
  settings.width = 40;
  settings.height = 32;
  return settings;
}

void expect_identical(const Image& a, const Image& b, const std::string& what) {
  EXPECT_EQ(test::compare(a, b, 0.0).max_abs, 0.0) << what << ": colour";
  EXPECT_EQ(channel_difference(a.depth, b.depth), 0.0) << what << ": depth";
  EXPECT_EQ(channel_difference(a.value, b.value), 0.0) << what << ": value";
}

class LayoutRender : public ::testing::TestWithParam<int> {};

TEST_P(LayoutRender, BlockedAndPrefetchedEqualLinear) {
  const Mode mode = modes()[std::size_t(GetParam())];
  // 41 x 37 x 33 voxels: 40 x 36 x 32 cells in blocks of 32, so two blocks
  // along x and y, the second partial, and one exactly full along z.
  const Volume volume = coulomb_uint16(glm::dvec3(1.0, 1.3, 0.8) / 40.0);
  Renderer renderer =
      test::make_renderer(volume, transfer_function(volume, mode.isosurfaces, mode.dense));
  RenderSettings settings;
  settings.width = 48;
  settings.height = 40;
  mode.settings(settings);
  for (const Camera& camera : {view_camera(Projection::Perspective, 30.0, 20.0),
                               view_camera(Projection::Orthographic, 200.0, -35.0)}) {
    const Image linear = render_as(renderer, camera, settings, VoxelLayout::Linear, 0);
    ASSERT_GT(test::max_alpha(linear), 0.05) << mode.name << ": blank test scene";
    const std::uint64_t samples = renderer.last_stats().samples;
    ASSERT_EQ(renderer.last_stats().voxel_layout, VoxelLayout::Linear);
    for (const int prefetch : {0, 4}) {
      for (const VoxelLayout layout : {VoxelLayout::Linear, VoxelLayout::Blocked}) {
        const Image image = render_as(renderer, camera, settings, layout, prefetch);
        const std::string what = mode.name + ", " + to_string(layout) + ", prefetch " +
                                 std::to_string(prefetch);
        EXPECT_EQ(renderer.last_stats().voxel_layout, layout) << what;
        EXPECT_EQ(renderer.last_stats().samples, samples) << what;
        expect_identical(linear, image, what);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, LayoutRender, ::testing::Range(0, int(modes().size())),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return modes()[std::size_t(info.param)].name;
                         });

TEST(VoxelLayout, EverySampleTypeGivesTheLinearImage) {
  const Volume base = coulomb_uint16(glm::dvec3(1.0) / 40.0);
  for (const VoxelType type : {VoxelType::UInt8, VoxelType::Int16, VoxelType::Float32}) {
    Renderer renderer = isosurface_renderer(as_type(base, type));
    RenderSettings settings = small_settings();
    settings.shading = Shading::Phong;
    const Camera camera = view_camera(Projection::Perspective, 140.0, 30.0);
    const Image linear = render_as(renderer, camera, settings, VoxelLayout::Linear, 0);
    ASSERT_GT(test::max_alpha(linear), 0.05);
    const Image blocked = render_as(renderer, camera, settings, VoxelLayout::Blocked, 4);
    EXPECT_EQ(renderer.last_stats().voxel_layout, VoxelLayout::Blocked);
    expect_identical(linear, blocked, std::string("type ") + to_string(type));
  }
}

TEST(VoxelLayout, BricksStayLinearAndSwitchingBackRebuildsTheVolume) {
  Renderer renderer = isosurface_renderer(coulomb_uint16(glm::dvec3(1.0) / 40.0));
  const RenderSettings settings = small_settings();
  const Camera camera = view_camera(Projection::Perspective, 30.0, 20.0);
  const Image linear = render_as(renderer, camera, settings, VoxelLayout::Linear, 0);
  // Blocked, then linear again on the same renderer: the device's copy
  // follows the tuning.
  const Image blocked = render_as(renderer, camera, settings, VoxelLayout::Blocked, 0);
  EXPECT_EQ(renderer.last_stats().voxel_layout, VoxelLayout::Blocked);
  const Image again = render_as(renderer, camera, settings, VoxelLayout::Linear, 0);
  EXPECT_EQ(renderer.last_stats().voxel_layout, VoxelLayout::Linear);
  expect_identical(linear, blocked, "blocked");
  expect_identical(linear, again, "linear after blocked");
  // Bricks are linear whatever the tuning says, and say so.
  const Image bricked =
      render_as(renderer, camera, settings, VoxelLayout::Blocked, 4, glm::ivec3(2, 1, 2));
  EXPECT_EQ(renderer.last_stats().voxel_layout, VoxelLayout::Linear);
  EXPECT_LE(test::compare(linear, bricked, kTolerance).max_abs, kTolerance);
}

// The layout itself, against its definition written out here: block b
// stores voxel min(dims - 1, b B + l) at ((b.z nb.y + b.y) nb.x + b.x)
// (B + 1)^3 + (l.z (B + 1) + l.y) (B + 1) + l.x, for l in [0, B]^3.
TEST(VoxelLayout, WritesEveryBlockAsItsCornersWithTheLastVoxelRepeated) {
  for (const glm::ivec3 dims : {glm::ivec3(9, 6, 13), glm::ivec3(5, 5, 5), glm::ivec3(2, 3, 2),
                                glm::ivec3(70, 33, 34)}) {
    for (const int block : {2, 4, 32}) {
      std::vector<std::byte> bytes(std::size_t(dims.x) * dims.y * dims.z * 2);
      for (std::size_t i = 0; i < bytes.size() / 2; ++i) {
        const std::uint16_t v = std::uint16_t(i * 7919 % 65521);
        std::memcpy(bytes.data() + 2 * i, &v, 2);
      }
      const Volume volume(dims, {1, 1, 1}, {0, 0, 0}, VoxelType::UInt16, bytes);
      const glm::ivec3 nb = detail::voxel_blocks(dims, block);
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(nb[a], (dims[a] - 1 + block - 1) / block) << "blocks along " << a;
      }
      const std::size_t s = std::size_t(block) + 1;
      ASSERT_EQ(detail::blocked_voxel_count(dims, block),
                std::size_t(nb.x) * nb.y * nb.z * s * s * s);
      std::vector<std::uint16_t> out(detail::blocked_voxel_count(dims, block), 0xdead);
      detail::write_blocked_voxels(volume, block, reinterpret_cast<std::byte*>(out.data()));
      int wrong = 0;
      for (int bz = 0; bz < nb.z; ++bz)
        for (int by = 0; by < nb.y; ++by)
          for (int bx = 0; bx < nb.x; ++bx)
            for (std::size_t lz = 0; lz < s; ++lz)
              for (std::size_t ly = 0; ly < s; ++ly)
                for (std::size_t lx = 0; lx < s; ++lx) {
                  const int x = std::min(dims.x - 1, bx * block + int(lx));
                  const int y = std::min(dims.y - 1, by * block + int(ly));
                  const int z = std::min(dims.z - 1, bz * block + int(lz));
                  const std::size_t at =
                      ((std::size_t(bz) * nb.y + by) * nb.x + bx) * s * s * s + (lz * s + ly) * s + lx;
                  std::uint16_t want;
                  std::memcpy(&want, bytes.data() + 2 * ((std::size_t(z) * dims.y + y) * dims.x + x), 2);
                  wrong += out[at] != want;
                }
      EXPECT_EQ(wrong, 0) << dims.x << "x" << dims.y << "x" << dims.z << ", block " << block;
    }
  }
}

}  // namespace
