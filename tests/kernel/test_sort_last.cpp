// Sort-last rendering (include/clrender/sort_last.hpp): bricks spread over
// several renderers, every ray's state carried from renderer to renderer
// in visibility order, piece by piece. The image must be the one-renderer
// image: equal to the same grid marched by one renderer (the same floats,
// so up to nothing but rounding), and within 1e-5 of the unbricked render,
// which test_bricks.cpp and the reference tests validate. Several devices
// come from device fission of the CPU (Device::split), as the issue asks.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/sort_last.hpp>
#include <memory>

#include "brick_cases.hpp"
#include "device_fixture.hpp"
#include "image_compare.hpp"
#include "render/bricks.hpp"

using namespace clrender;
using namespace clrender::test_bricks;

namespace {

// The sub-devices, made once (fission and contexts cost time).
std::vector<Device>& sub_devices() {
  static std::vector<Device> devices = [] {
    const Device& d = test::shared_device();
    return d.info().compute_units >= 2 ? d.split(2) : std::vector<Device>();
  }();
  return devices;
}

void expect_same_image(const Image& expected, const Image& got, double tolerance,
                       const std::string& what) {
  const test::Difference d = test::compare(expected, got, tolerance);
  EXPECT_LE(d.max_abs, tolerance) << what << ": " << d.describe();
  EXPECT_LE(channel_difference(expected.depth, got.depth), tolerance * 10.0) << what << ": depth";
  if (!expected.value.empty() || !got.value.empty()) {
    EXPECT_LE(channel_difference(expected.value, got.value), 1e-3) << what << ": value";
  }
}

}  // namespace

TEST(SortLast, GridSplitsTheLongestAxesFirst) {
  const glm::ivec3 dims(41, 37, 33);
  EXPECT_EQ(sort_last_grid(dims, 1), glm::ivec3(1, 1, 1));
  EXPECT_EQ(sort_last_grid(dims, 2), glm::ivec3(2, 1, 1));
  EXPECT_EQ(sort_last_grid(dims, 3), glm::ivec3(3, 1, 1));
  EXPECT_EQ(sort_last_grid(dims, 4), glm::ivec3(2, 2, 1));
  EXPECT_EQ(sort_last_grid(dims, 6), glm::ivec3(3, 2, 1));
  EXPECT_EQ(sort_last_grid(dims, 8), glm::ivec3(2, 2, 2));
  EXPECT_EQ(sort_last_grid(glm::ivec3(9, 9, 200), 4), glm::ivec3(1, 1, 4));
  EXPECT_EQ(sort_last_grid(glm::ivec3(65), 2), glm::ivec3(1, 1, 2)) << "ties: z first";
  EXPECT_EQ(sort_last_grid(glm::ivec3(65), 4), glm::ivec3(1, 2, 2));
  EXPECT_THROW(sort_last_grid(glm::ivec3(3, 3, 3), 5), InputError);
  EXPECT_THROW(sort_last_grid(dims, 0), InputError);
}

// Pieces tile the image row by row, and each lists, in visibility order,
// exactly the bricks whose rays reach into it: the brute force over every
// pixel's ray agrees (a brick a pixel's ray meets is listed; a listed brick
// is met by some ray of the piece, up to the two-pixel margin).
TEST(SortLast, PlanListsEveryBrickAPiecesRaysMeet) {
  const Volume volume = coulomb_uint16({0.025, 0.025, 0.025});
  RenderSettings settings;
  settings.width = 300;
  settings.height = 100;
  const glm::ivec3 grid(3, 2, 2);
  const Camera camera = view_camera(Projection::Perspective, 30.0, 20.0);
  const SortLastPlan plan = plan_sort_last(volume, camera, settings, grid);
  ASSERT_EQ(plan.pieces.size(), 3u * 4u);  // 128 + 128 + 44 columns, 32 + 32 + 32 + 4 rows
  EXPECT_EQ(plan.pieces.back().x1, 300);
  EXPECT_EQ(plan.pieces.back().y1, 100);
  ASSERT_EQ(plan.order.size(), 12u);
  const std::vector<detail::Brick> bricks = detail::split_bricks(volume.dims(), grid, 0);
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 3.0);
  std::size_t listed = 0;
  for (const SortLastPlan::Piece& p : plan.pieces) {
    // In the order of plan.order.
    std::size_t at = 0;
    for (int b : p.bricks) {
      while (at < plan.order.size() && plan.order[at] != b) ++at;
      EXPECT_LT(at, plan.order.size()) << "brick " << b << " out of order";
    }
    listed += p.bricks.size();
    // Every brick a ray of the piece meets (its owned box, in world units).
    for (int y = p.y0; y < p.y1; y += 3) {
      for (int x = p.x0; x < p.x1; x += 3) {
        glm::dvec3 o, d;
        frame.ray(x, y, settings.width, settings.height, o, d);
        for (std::size_t b = 0; b < bricks.size(); ++b) {
          const glm::dvec3 lo = volume.origin() + glm::dvec3(bricks[b].own_lo) * volume.spacing();
          const glm::dvec3 hi = volume.origin() + glm::dvec3(bricks[b].own_hi) * volume.spacing();
          double t0 = 0.0, t1 = INFINITY;
          for (int a = 0; a < 3; ++a) {
            const double u = (lo[a] - o[a]) / d[a], v = (hi[a] - o[a]) / d[a];
            t0 = std::max(t0, std::min(u, v));
            t1 = std::min(t1, std::max(u, v));
          }
          if (t0 > t1) continue;
          EXPECT_NE(std::find(p.bricks.begin(), p.bricks.end(), int(b)), p.bricks.end())
              << "pixel " << x << "," << y << " meets brick " << b;
        }
      }
    }
  }
  EXPECT_LT(listed, plan.pieces.size() * 12u) << "some pieces skip some bricks";
}

struct SortLastCase {
  const char* mode;
  Projection projection;
  double azimuth, elevation;
};

class SortLastRender : public ::testing::TestWithParam<SortLastCase> {};

// Two sub-devices and the whole device (three renderers), bricks dealt out
// one each and interleaved (every piece crosses renderers several times).
TEST_P(SortLastRender, EqualsOneRenderer) {
  if (sub_devices().size() < 2) GTEST_SKIP() << "the device has fewer than 2 compute units";
  const SortLastCase c = GetParam();
  Mode mode;
  for (const Mode& m : modes()) {
    if (m.name == c.mode) mode = m;
  }
  ASSERT_FALSE(mode.name.empty()) << c.mode;
  const Volume volume = coulomb_uint16(glm::dvec3(1.0, 1.3, 0.8) / 40.0);
  const TransferFunction tf = transfer_function(volume, mode.isosurfaces, mode.dense);
  RenderSettings settings;
  settings.width = 136;   // pieces of 128 and 8 columns
  settings.height = 72;  // and of 32, 32 and 8 rows
  mode.settings(settings);
  const Camera camera = view_camera(c.projection, c.azimuth, c.elevation);

  Renderer one(test::shared_device());
  one.set_volume(volume);
  one.set_transfer_function(tf);
  const Image whole = one.render(camera, settings);
  ASSERT_GT(test::max_alpha(whole), 0.05) << "blank test scene";

  std::vector<std::unique_ptr<Renderer>> owned;
  owned.push_back(std::make_unique<Renderer>(sub_devices()[0]));
  owned.push_back(std::make_unique<Renderer>(sub_devices()[1]));
  owned.push_back(std::make_unique<Renderer>(test::shared_device()));
  std::vector<Renderer*> renderers;
  for (auto& r : owned) {
    r->set_volume(volume);
    r->set_transfer_function(tf);
    renderers.push_back(r.get());
  }
  struct Split {
    glm::ivec3 grid;
    std::vector<int> owner;
  };
  const Split splits[] = {
      {sort_last_grid(volume.dims(), 3), {0, 1, 2}},
      {{3, 1, 2}, {0, 1, 2, 1, 2, 0}},
      {{2, 2, 2}, {0, 1, 1, 0, 2, 0, 1, 2}},
  };
  for (const Split& split : splits) {
    RenderTuning tuning;
    tuning.bricks = split.grid;
    const std::string what = mode.name + ", bricks " + std::to_string(split.grid.x) + "," +
                             std::to_string(split.grid.y) + "," + std::to_string(split.grid.z);
    RenderStats stats;
    const Image sorted = render_sort_last(renderers, split.owner, camera, settings, tuning, &stats);
    const Image bricked = one.render(camera, settings, tuning);
    // The same passes over the same floats: nothing but rounding apart.
    expect_same_image(bricked, sorted, 1e-6, what + " vs one renderer, same bricks");
    EXPECT_EQ(stats.samples, one.last_stats().samples) << what;
    expect_same_image(whole, sorted, kTolerance, what + " vs unbricked");
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, SortLastRender,
    ::testing::Values(SortLastCase{"si_pre", Projection::Perspective, 30.0, 20.0},
                      SortLastCase{"early_termination", Projection::Perspective, 200.0, -35.0},
                      SortLastCase{"si_post_iso_transmissive_exact", Projection::Orthographic,
                                   110.0, 75.0},
                      SortLastCase{"std_pre_iso_phong", Projection::Perspective, 300.0, 10.0},
                      SortLastCase{"blend_max", Projection::Orthographic, 45.0, 30.0},
                      SortLastCase{"blend_average", Projection::Perspective, 150.0, -60.0},
                      SortLastCase{"clipped_cropped", Projection::Perspective, 30.0, 20.0},
                      SortLastCase{"long_steps", Projection::Orthographic, 250.0, 5.0}),
    [](const auto& info) { return std::string(info.param.mode); });

// What one MPI rank does, in one process: each renderer holds only a part
// of the volume (its bricks and ghost layers, block-aligned), given the
// whole's value and block ranges, and marches the pieces in visibility
// order, the state passed on by hand.
TEST(SortLast, PartsOfTheVolumeMarchedInOrderGiveTheWholeImage) {
  const Volume volume = coulomb_uint16({0.025, 0.03, 0.02});
  const TransferFunction tf = transfer_function(volume, true, false);
  RenderSettings settings;
  settings.width = 40;
  settings.height = 48;
  settings.termination_opacity = 0.6;  // stops rays in every brick
  const Camera camera = view_camera(Projection::Perspective, 140.0, 35.0);
  Renderer one(test::shared_device());
  one.set_volume(volume);
  one.set_transfer_function(tf);
  const Image whole = one.render(camera, settings);
  ASSERT_GT(test::max_alpha(whole), 0.05);

  const glm::ivec3 grid(1, 2, 2);
  RenderTuning tuning;
  tuning.bricks = grid;
  const std::vector<detail::Brick> bricks =
      detail::split_bricks(volume.dims(), grid, detail::brick_ghost(volume, settings));
  std::vector<std::unique_ptr<Renderer>> parts;
  for (const detail::Brick& b : bricks) {
    // The brick's voxels, widened to whole blocks, copied out.
    const VoxelBox box =
        sort_last_box(volume.dims(), volume.spacing(), settings, grid, int(&b - bricks.data()));
    for (int a = 0; a < 3; ++a) {
      EXPECT_LE(box.lo[a], b.origin[a]);
      EXPECT_GE(box.lo[a] + box.dims[a], b.origin[a] + b.dims[a]);
    }
    const Volume part = volume.crop(box);
    EXPECT_TRUE(part.is_part());
    EXPECT_THROW(Volume::part(volume.dims(), volume.spacing(), volume.origin(), volume.type(),
                              {box.lo + glm::ivec3(1, 0, 0), box.dims - glm::ivec3(1, 0, 0)},
                              nullptr, 0),
                 InputError);
    auto r = std::make_unique<Renderer>(test::shared_device());
    r->set_volume(part.with_ranges(volume.value_min(), volume.value_max(),
                                   std::make_shared<BlockRanges>(volume.block_ranges())));
    r->set_transfer_function(tf);
    EXPECT_THROW(r->render(camera, settings), Error) << "a part renders only its bricks";
    parts.push_back(std::move(r));
  }
  const SortLastPlan plan = plan_sort_last(volume, camera, settings, grid);
  Image image(settings.width, settings.height);
  for (std::size_t b = 0; b < parts.size(); ++b) {
    parts[b]->begin_march(camera, settings, tuning, {int(b)});
  }
  for (const SortLastPlan::Piece& piece : plan.pieces) {
    RayStates states = fresh_ray_states(settings.width, piece);
    for (int b : piece.bricks) parts[std::size_t(b)]->march(states);
    store_ray_states(states, image);
  }
  expect_same_image(whole, image, kTolerance, "parts");
  // A part asked for a brick it does not hold.
  RayStates states = fresh_ray_states(settings.width, plan.pieces[0]);
  EXPECT_THROW(parts[0]->march(states, {3}), Error);
  EXPECT_THROW(parts[0]->begin_march(camera, settings, tuning, {3}), Error);
  // States that are not rows of the image.
  RayStates wrong = fresh_ray_states(settings.width + 1, plan.pieces[0]);
  parts[0]->begin_march(camera, settings, tuning, {0});
  EXPECT_THROW(parts[0]->march(wrong), Error);
  // A render ends the frame begun.
  EXPECT_THROW(parts[0]->render(camera, settings), Error);
  EXPECT_THROW(parts[0]->march(states), Error);
}

TEST(SortLast, BadOwnersAreRefused) {
  const Volume volume = coulomb_uint16({0.025, 0.025, 0.025});
  Renderer r(test::shared_device());
  r.set_volume(volume);
  RenderSettings settings;
  settings.width = settings.height = 16;
  RenderTuning tuning;
  tuning.bricks = {2, 1, 1};
  std::vector<Renderer*> renderers = {&r};
  EXPECT_THROW(render_sort_last(renderers, {0}, Camera{}, settings, tuning), Error);
  EXPECT_THROW(render_sort_last(renderers, {0, 1}, Camera{}, settings, tuning), Error);
  EXPECT_NO_THROW(render_sort_last(renderers, {0, 0}, Camera{}, settings, tuning));
}
