// Bricks (RenderTuning::bricks, docs/api.md "Bricks"): the volume split
// into a grid of bricks with ghost layers, one kernel pass per brick in
// visibility order, the rays' state carried between passes. Every segment
// belongs to exactly one brick and is computed from the same floats, so a
// bricked render must equal the unbricked one (already validated against
// the reference and the closed forms) within 1e-5 in every mode: both
// integrals and classifications, shading, silhouettes, isosurfaces, the
// blend modes, clipping, early termination, steps longer than a voxel,
// anisotropic spacing, both projections, 1 and 16 lanes, with and without
// empty-space skipping, and uneven brick grids.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "cl/device_impl.hpp"
#include "device_fixture.hpp"
#include "image_compare.hpp"
#include "brick_cases.hpp"
#include "render/bricks.hpp"

using namespace clrender;

namespace {

using namespace clrender::test_bricks;

using BrickCase = std::tuple<int /*mode*/, int /*lanes*/>;
class BrickedRender : public ::testing::TestWithParam<BrickCase> {};

TEST_P(BrickedRender, EqualsTheUnbrickedRender) {
  const auto [mode_index, lanes] = GetParam();
  const Mode mode = modes()[std::size_t(mode_index)];
  struct View {
    const char* name;
    Projection projection;
    double azimuth, elevation;
    glm::dvec3 spacing;
  };
  const View views[] = {
      {"perspective", Projection::Perspective, 30.0, 20.0, {1.0, 1.0, 1.0}},
      {"orthographic, anisotropic", Projection::Orthographic, 200.0, -35.0, {1.0, 1.6, 0.7}},
      {"perspective from below", Projection::Perspective, 110.0, 75.0, {0.8, 0.8, 1.3}},
  };
  double worst = 0.0;
  for (const View& view : views) {
    const Volume volume = coulomb_uint16(view.spacing / 40.0);
    Renderer renderer =
        test::make_renderer(volume, transfer_function(volume, mode.isosurfaces, mode.dense));
    const Camera camera = view_camera(view.projection, view.azimuth, view.elevation);
    RenderSettings settings;
    settings.width = 48;
    settings.height = 40;
    mode.settings(settings);
    for (const bool skipping : {true, false}) {
      if (!skipping && lanes != 1) continue;  // once is enough (CI time)
      const Image whole = render(renderer, camera, settings, {1, 1, 1}, lanes, skipping);
      ASSERT_GT(test::max_alpha(whole), 0.05) << mode.name << ": blank test scene";
      for (const glm::ivec3 grid : {glm::ivec3(2, 2, 2), glm::ivec3(3, 1, 2), glm::ivec3(1, 5, 1)}) {
        const Image bricked = render(renderer, camera, settings, grid, lanes, skipping);
        const std::string what = mode.name + ", " + view.name + ", bricks " +
                                 std::to_string(grid.x) + "," + std::to_string(grid.y) + "," +
                                 std::to_string(grid.z) + (skipping ? "" : ", no skipping");
        const test::Difference d = test::compare(whole, bricked, kTolerance);
        EXPECT_LE(d.max_abs, kTolerance) << what << ": " << d.describe();
        EXPECT_LE(channel_difference(whole.depth, bricked.depth), 1e-4) << what << ": depth";
        EXPECT_LE(channel_difference(whole.value, bricked.value), 1e-3) << what << ": value";
        worst = std::max(worst, d.max_abs);
      }
    }
  }
  RecordProperty("worst_rgba_difference", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(Modes, BrickedRender,
                         ::testing::Combine(::testing::Range(0, int(modes().size())),
                                            ::testing::Values(1, 16)),
                         [](const auto& info) {
                           return modes()[std::size_t(std::get<0>(info.param))].name + "_lanes" +
                                  std::to_string(std::get<1>(info.param));
                         });

// Rays along a grid axis, entering on a voxel plane, with a step of half a
// voxel: every other segment starts exactly on a voxel plane, and so on
// each brick face. Each must be owned once (the face belongs to the brick
// above it), or a segment would be composited twice or not at all.
TEST(Bricks, SegmentsStartingOnABrickFaceAreCountedOnce) {
  const Volume volume = coulomb_uint16({0.025, 0.025, 0.025});
  for (const Classification c : {Classification::Preintegrated, Classification::Post}) {
    Renderer renderer = test::make_renderer(volume, transfer_function(volume, true, true));
    RenderSettings settings;
    settings.width = settings.height = 32;
    settings.classification = c;
    settings.termination_opacity = 1.0;
    for (const double azimuth : {0.0, 90.0, 180.0, 270.0}) {
      Camera camera;
      camera.projection = Projection::Orthographic;
      camera.azimuth_deg = azimuth;
      camera.zoom = 1.3;
      const Image whole = render(renderer, camera, settings, {1, 1, 1}, 1, true);
      ASSERT_GT(test::max_alpha(whole), 0.05);
      for (const glm::ivec3 grid : {glm::ivec3(4, 1, 4), glm::ivec3(5, 3, 2)}) {
        const Image bricked = render(renderer, camera, settings, grid, 1, true);
        const test::Difference d = test::compare(whole, bricked, kTolerance);
        EXPECT_LE(d.max_abs, kTolerance)
            << to_string(c) << ", azimuth " << azimuth << ": " << d.describe();
      }
    }
  }
}

// The split itself: neighbours share their face, the owned cells tile the
// volume, the ghost layer is clamped to it, and more bricks than cells is
// refused with the axis named.
TEST(Bricks, SplitTilesTheVolumeWithSharedFacesAndGhostLayers) {
  const glm::ivec3 dims(41, 37, 9);
  const std::vector<detail::Brick> bricks = detail::split_bricks(dims, {3, 2, 8}, 2);
  ASSERT_EQ(bricks.size(), 48u);
  for (int a = 0; a < 3; ++a) {
    std::vector<int> faces;
    for (const detail::Brick& b : bricks) {
      if (b.index[(a + 1) % 3] != 0 || b.index[(a + 2) % 3] != 0) continue;
      if (b.index[a] == 0) {
        EXPECT_EQ(b.own_lo[a], 0);
        EXPECT_TRUE(b.open_lo[a]);
      }
      faces.push_back(b.own_hi[a]);
      EXPECT_LT(b.own_lo[a], b.own_hi[a]) << "every brick owns a cell";
      EXPECT_EQ(b.origin[a], std::max(0, b.own_lo[a] - 2));
      EXPECT_EQ(b.origin[a] + b.dims[a] - 1, std::min(dims[a] - 1, b.own_hi[a] + 2));
    }
    EXPECT_EQ(faces.back(), dims[a] - 1);
  }
  for (std::size_t i = 1; i < bricks.size(); ++i) {
    if (bricks[i].index.x > 0) EXPECT_EQ(bricks[i].own_lo.x, bricks[i - 1].own_hi.x);
  }
  try {
    (void)detail::split_bricks(dims, {1, 1, 9}, 2);
    FAIL() << "9 bricks along z for 9 voxels accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("9 along z for a volume of 9 voxels"), std::string::npos)
        << e.what();
  }
}

// The visibility order: for eyes all around (and inside) the grid, every
// ray from the eye through the bricks meets them in the order given
// (checked by walking sample rays and noting the bricks they pass).
TEST(Bricks, VisibilityOrderIsFrontToBackForEveryRay) {
  const glm::ivec3 dims(33, 25, 17), grid(3, 2, 4);
  const std::vector<detail::Brick> bricks = detail::split_bricks(dims, grid, 1);
  const auto brick_at = [&](glm::dvec3 p) {
    glm::ivec3 g;
    for (int a = 0; a < 3; ++a) {
      g[a] = grid[a] - 1;
      for (int b = 0; b < grid[a]; ++b) {
        const detail::Brick& br = bricks[std::size_t(
            a == 0 ? b : a == 1 ? b * grid.x : b * grid.x * grid.y)];
        if (p[a] < br.own_hi[a]) {
          g[a] = b;
          break;
        }
      }
    }
    return (g.z * grid.y + g.y) * grid.x + g.x;
  };
  std::uint32_t state = 11;
  const auto uniform = [&] {
    state = state * 1664525u + 1013904223u;
    return double(state >> 8) / double(1u << 24);
  };
  for (int trial = 0; trial < 60; ++trial) {
    const bool perspective = trial % 3 != 0;
    const glm::dvec3 eye(uniform() * 80 - 24, uniform() * 60 - 18, uniform() * 50 - 16);
    const glm::dvec3 forward = glm::dvec3(16, 12, 8) - eye;
    const std::vector<int> order =
        detail::visibility_order(bricks, grid, perspective, eye, forward);
    ASSERT_EQ(order.size(), bricks.size());
    std::vector<int> rank(bricks.size());
    for (std::size_t k = 0; k < order.size(); ++k) rank[std::size_t(order[k])] = int(k);
    for (int r = 0; r < 40; ++r) {
      const glm::dvec3 target(uniform() * 32, uniform() * 24, uniform() * 16);
      const glm::dvec3 from = perspective ? eye : target - 3.0 * forward;
      const glm::dvec3 dir = perspective ? target - eye : forward;
      int last = -1;
      for (int s = 0; s <= 4000; ++s) {
        const glm::dvec3 p = from + dir * (s / 1000.0);
        if (p.x < 0 || p.y < 0 || p.z < 0 || p.x > 32 || p.y > 24 || p.z > 16) continue;
        const int b = brick_at(p);
        ASSERT_GE(rank[std::size_t(b)], last) << "trial " << trial << " ray " << r;
        last = rank[std::size_t(b)];
      }
    }
  }
}

// A volume over the device's allocation limit is split into as few bricks
// as fit, and renders the same image; bricks over the device's memory
// stream through it; a volume whose smallest possible bricks still do not
// fit is refused before anything is enqueued.
TEST(Bricks, AVolumeOverTheAllocationLimitIsBrickedAutomatically) {
  Device device;
  const Volume volume = coulomb_uint16({0.025, 0.025, 0.025});  // 41 x 37 x 33 uint16, 100 KB
  const TransferFunction tf = transfer_function(volume, true);
  Camera camera;
  camera.azimuth_deg = 40.0;
  RenderSettings settings;
  settings.width = settings.height = 32;
  settings.classification = Classification::Post;  // no table over the lowered limit
  Renderer renderer(device);
  renderer.set_volume(volume);
  renderer.set_transfer_function(tf);
  const Image whole = renderer.render(camera, settings);
  EXPECT_EQ(renderer.last_stats().bricks, glm::ivec3(1));
  DeviceInfo& info = device.impl().info;
  const DeviceInfo real = info;
  info.max_alloc_bytes = 70000;  // the 1D table's 64 KiB fits, the volume's 100 KB not
  Renderer small(device);
  small.set_volume(volume);
  small.set_transfer_function(tf);
  const Image bricked = small.render(camera, settings);
  const glm::ivec3 grid = small.last_stats().bricks;
  EXPECT_GT(grid.x * grid.y * grid.z, 1);
  EXPECT_LE(detail::largest_brick_bytes(
                detail::split_bricks(volume.dims(), grid, detail::brick_ghost(volume, settings)),
                volume.type()),
            70000u);
  EXPECT_LE(test::compare(whole, bricked, kTolerance).max_abs, kTolerance);
  // Bricks the device's memory cannot hold all at once stream through it,
  // one pass at a time: the same image.
  info = real;
  info.global_mem_bytes = (std::size_t(64) << 20) + 60000;
  Renderer streamed(device);
  streamed.set_volume(volume);
  streamed.set_transfer_function(tf);
  RenderTuning eight;
  eight.bricks = {2, 2, 2};
  const Image through = streamed.render(camera, settings, eight);
  EXPECT_LE(test::compare(whole, through, kTolerance).max_abs, kTolerance);
  info.max_alloc_bytes = 64;
  info.global_mem_bytes = real.global_mem_bytes;
  Renderer tiny(device);
  tiny.set_volume(volume);
  try {
    (void)tiny.render(camera, settings);
    ADD_FAILURE() << "no DeviceError";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("volume brick of"), std::string::npos) << e.what();
  }
  info = real;
}

}  // namespace
