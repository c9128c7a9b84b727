// Empty-space skipping must change no pixel (beyond float rounding) while
// taking fewer samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <clrender/renderer.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <tuple>

#include "device_fixture.hpp"
#include "image_compare.hpp"
#include "render/empty_space.hpp"

using namespace clrender;

namespace {

struct WithAndWithout {
  Image plain;
  std::uint64_t plain_samples;
  Image skipped;
  std::uint64_t skipped_samples;
};

// The same render without empty-space skipping and with it.
WithAndWithout render_both(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                           RenderSettings settings, int lanes = 0) {
  Renderer renderer = test::make_renderer(volume, tf);
  RenderTuning tuning;
  tuning.rays_per_item = lanes;
  tuning.empty_space_skipping = false;
  Image plain = renderer.render(camera, settings, tuning);
  const std::uint64_t plain_samples = renderer.last_stats().samples;
  tuning.empty_space_skipping = true;
  Image skipped = renderer.render(camera, settings, tuning);
  return {std::move(plain), plain_samples, std::move(skipped), renderer.last_stats().samples};
}

// Unshaded, post-classified and pre-integrated: skipping changes no pixel
// (1e-5) and takes less than `sample_fraction` of the samples.
void expect_no_pixel_changes(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                             int size, double min_alpha, double sample_fraction,
                             const std::string& label) {
  RenderSettings settings;
  settings.width = settings.height = size;
  settings.termination_opacity = 1.0;
  for (auto classification : {Classification::Post, Classification::Preintegrated}) {
    settings.classification = classification;
    const auto [plain, plain_samples, skipped, skipped_samples] =
        render_both(volume, tf, camera, settings);
    ASSERT_GT(test::max_alpha(plain), min_alpha) << label;
    const test::Difference d = test::compare(plain, skipped, 1e-5);
    EXPECT_LT(d.max_abs, 1e-5) << label << ": " << d.describe();
    EXPECT_LT(double(skipped_samples), sample_fraction * double(plain_samples))
        << label << ": " << plain_samples << " -> " << skipped_samples;
  }
}

// Skipping changes no pixel (1e-5) and no depth (1e-4) of a render whose
// image is not blank (alpha > 0.3), with more than `min_finite` finite
// depths, and skips something.
void expect_no_change_with_depth(const Volume& volume, const TransferFunction& tf,
                                 const Camera& camera, const RenderSettings& settings,
                                 const std::string& label, int min_finite) {
  const auto [plain, plain_samples, skipped, skipped_samples] =
      render_both(volume, tf, camera, settings);
  ASSERT_GT(test::max_alpha(plain), 0.3) << label;
  EXPECT_LT(skipped_samples, plain_samples) << label << ": nothing was skipped";
  const test::Difference d = test::compare(plain, skipped, 1e-5);
  EXPECT_LT(d.max_abs, 1e-5) << label << ": " << d.describe();
  int finite = 0;
  for (std::size_t i = 0; i < plain.depth.size(); ++i) {
    if (std::isinf(plain.depth[i])) {
      EXPECT_TRUE(std::isinf(skipped.depth[i])) << label << " pixel " << i;
      continue;
    }
    EXPECT_NEAR(skipped.depth[i], plain.depth[i], 1e-4) << label << " pixel " << i;
    ++finite;
  }
  EXPECT_GT(finite, min_finite) << label;
}

}  // namespace

using SkipCase = std::tuple<Integral, Classification, Shading>;
class EmptySpaceSkipping : public ::testing::TestWithParam<SkipCase> {};

TEST_P(EmptySpaceSkipping, ChangesNoPixelAndSavesSamples) {
  const auto [integral, classification, shading] = GetParam();
  // Coulomb potentials with a shell near the charges and an isosurface
  // around them: most of the volume is empty.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Coulomb}, 64);
  const double lo = volume.value_min(), hi = volume.value_max();
  const TransferFunction tf({{0.0, {0.9, 0.9, 0.9}}, {1.0, {1.0, 0.5, 0.2}}},
                            {{0.0, 0.0}, {0.3, 0.0}, {0.4, 12.0}, {0.5, 0.0}, {1.0, 0.0}},
                            {{lo + 0.15 * (hi - lo), 0.4, {0.2, 0.6, 1.0}}});
  Camera camera;
  camera.azimuth_deg = 30.0;
  camera.elevation_deg = 40.0;
  RenderSettings settings;
  settings.width = settings.height = 48;
  settings.integral = integral;
  settings.classification = classification;
  settings.shading = shading;
  settings.termination_opacity = 1.0;
  const auto [plain, plain_samples, skipped, skipped_samples] =
      render_both(volume, tf, camera, settings);
  ASSERT_GT(test::max_alpha(plain), 0.3);
  const test::Difference d = test::compare(plain, skipped, 1e-5);
  // Restarts re-sample the same positions up to float rounding of x_near +
  // i d; a crossing's gradient may be interpolated from the restart sample.
  EXPECT_LT(d.max_abs, shading == Shading::None ? 1e-5 : 1e-4) << d.describe();
  EXPECT_LT(double(skipped_samples), 0.7 * double(plain_samples))
      << plain_samples << " -> " << skipped_samples;
}

INSTANTIATE_TEST_SUITE_P(
    Modes, EmptySpaceSkipping,
    ::testing::Combine(::testing::Values(Integral::ScaleInvariant, Integral::Standard),
                       ::testing::Values(Classification::Post, Classification::Preintegrated),
                       ::testing::Values(Shading::None, Shading::Transmissive)));

TEST(EmptySpaceSkipping, CellSizeGrowsWithTheVolume) {
  const auto cell = [](glm::ivec3 dims) { return detail::macro_cell_size(dims); };
  EXPECT_EQ(cell({2, 2, 2}), 8);
  EXPECT_EQ(cell({128, 128, 128}), 8);
  EXPECT_EQ(cell({181, 217, 181}), 16);  // the largest axis decides
  EXPECT_EQ(cell({256, 256, 256}), 16);
  EXPECT_EQ(cell({512, 512, 512}), 32);
  EXPECT_EQ(cell({4096, 2, 2}), 32);
}

// Every cell size, on long thin volumes that pick 16 and 32: the march skips
// and restarts exactly as with 8.
TEST(EmptySpaceSkipping, EveryCellSizeChangesNoPixel) {
  for (int length : {300, 500}) {
    std::vector<float> v(std::size_t(length) * 20 * 20);
    for (int z = 0; z < 20; ++z)
      for (int y = 0; y < 20; ++y)
        for (int x = 0; x < length; ++x) {
          // Two blobs along x, empty in between.
          const double dx = std::min(std::abs(x - length / 5), std::abs(x - 4 * length / 5));
          v[(std::size_t(z) * 20 + y) * length + x] =
              float(std::exp(-(dx * dx + (y - 10) * (y - 10) + (z - 10) * (z - 10)) / 30.0));
        }
    const Volume volume = Volume::from_floats({length, 20, 20}, {1, 1, 1}, {0, 0, 0}, v);
    ASSERT_EQ(detail::macro_cell_size(volume.dims()), length == 300 ? 16 : 32);
    const TransferFunction tf({{0.0, {1.0, 0.8, 0.6}}},
                              {{0.0, 0.0}, {0.3, 0.0}, {0.6, 2.0}, {1.0, 4.0}});
    Camera camera;
    camera.azimuth_deg = 80.0;  // looking nearly along x, through both blobs
    camera.elevation_deg = 10.0;
    expect_no_pixel_changes(volume, tf, camera, 32, 0.1, 0.8, "length " + std::to_string(length));
  }
}

TEST(EmptySpaceSkipping, CellsNearAttenuationOrIsosurfacesAreKept) {
  // Values 0..1 in one cell column; attenuation only above 0.8.
  std::vector<float> v(9 * 2 * 2);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = float(i % 9) / 8.0f;
  const Volume volume = Volume::from_floats({9, 2, 2}, {1, 1, 1}, {0, 0, 0}, v);
  const detail::MacroGrid grid = detail::build_macro_grid(volume);
  ASSERT_EQ(grid.dims, glm::ivec3(1, 1, 1));
  EXPECT_EQ(grid.lo[0], 0.0f);
  EXPECT_EQ(grid.hi[0], 1.0f);
  const TransferFunction tf({{0, {1, 1, 1}}}, {{0.0, 0.0}, {0.8, 0.0}, {0.9, 1.0}});
  EXPECT_EQ(detail::empty_cells(grid, tf, {}, 0.0, 1.0, 0.0)[0], 0);
  const TransferFunction clear({{0, {1, 1, 1}}}, {{0.0, 0.0}, {1.0, 0.0}});
  EXPECT_EQ(detail::empty_cells(grid, clear, {}, 0.0, 1.0, 0.0)[0], 1);
  EXPECT_EQ(detail::empty_cells(grid, clear, {0.5}, 0.0, 1.0, 0.0)[0], 0);  // an isosurface
  // A cell whose range ends within the margin of attenuation is kept.
  const TransferFunction above({{0, {1, 1, 1}}}, {{0.0, 0.0}, {0.5, 0.0}, {0.6, 1.0}});
  EXPECT_EQ(detail::empty_cells(grid, above, {}, 0.0, 2.0, 0.0)[0], 0);   // range 0..2
  EXPECT_EQ(detail::empty_cells(grid, above, {}, 0.0, 0.45, 0.0)[0], 1);  // range 0..0.45
  EXPECT_EQ(detail::empty_cells(grid, above, {}, 0.0, 0.45, 0.1)[0], 0);  // margin reaches it
}

// The chessboard distance to the nearest kept cell, against brute force.
TEST(EmptySpaceSkipping, DistancesMatchBruteForce) {
  std::srand(7);
  for (const glm::ivec3 dims : {glm::ivec3(1, 1, 1), glm::ivec3(5, 3, 7), glm::ivec3(17, 9, 4)}) {
    for (const int keep_one_in : {3, 40, 0}) {  // 0: every cell empty
      const std::size_t cells = std::size_t(dims.x) * dims.y * dims.z;
      std::vector<std::uint8_t> empty(cells, 1);
      for (auto& e : empty) e = keep_one_in && std::rand() % keep_one_in == 0 ? 0 : 1;
      const std::vector<std::uint8_t> dist = detail::empty_distances(dims, empty);
      ASSERT_EQ(dist.size(), cells);
      for (std::size_t c = 0; c < cells; ++c) {
        const glm::ivec3 p(int(c % dims.x), int(c / dims.x % dims.y), int(c / (dims.x * dims.y)));
        int best = 255;
        for (std::size_t o = 0; o < cells; ++o) {
          if (empty[o]) continue;
          const glm::ivec3 q(int(o % dims.x), int(o / dims.x % dims.y), int(o / (dims.x * dims.y)));
          const glm::ivec3 a = glm::abs(p - q);
          best = std::min(best, std::max(a.x, std::max(a.y, a.z)));
        }
        ASSERT_EQ(int(dist[c]), best)
            << "cell " << c << " of " << dims.x << "x" << dims.y << "x" << dims.z;
      }
    }
  }
}

// One small blob in a corner of a large empty volume: rays jump across
// cubes of several cells at once, and no pixel changes.
TEST(EmptySpaceSkipping, JumpsAcrossEmptyCubesChangeNoPixel) {
  const int n = 96;
  std::vector<float> v(std::size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r2 = (x - 70) * (x - 70) + (y - 64) * (y - 64) + (z - 60) * (z - 60);
        v[(std::size_t(z) * n + y) * n + x] = float(std::exp(-r2 / 60.0));
      }
  const Volume volume = Volume::from_floats({n, n, n}, {1, 1, 1}, {0, 0, 0}, v);
  const TransferFunction tf({{0.0, {1.0, 0.8, 0.6}}},
                            {{0.0, 0.0}, {0.2, 0.0}, {0.5, 3.0}, {1.0, 6.0}},
                            {{0.1, 0.5, {0.2, 0.6, 1.0}}});
  const detail::MacroGrid grid = detail::build_macro_grid(volume);
  const std::vector<std::uint8_t> dist =
      detail::empty_distances(grid.dims, detail::empty_cells(grid, tf, {0.1}, 0.0, 1.0, 0.02));
  ASSERT_GE(*std::max_element(dist.begin(), dist.end()), 4);  // cubes of 7 cells and more
  Camera camera;
  camera.azimuth_deg = 200.0;  // in through the empty side
  camera.elevation_deg = 25.0;
  expect_no_pixel_changes(volume, tf, camera, 40, 0.3, 0.5, "blob in a corner");
}

// An isosurface crossed just before the ray enters an empty cell: the
// crossing lies between the last sample and the look-up, and must still be
// composited when the ray skips what follows.
TEST(EmptySpaceSkipping, KeepsACrossingJustBeforeAnEmptyCell) {
  const int nx = 32, ny = 8, nz = 8;
  std::vector<float> v(std::size_t(nx) * ny * nz);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        // Voxel 7 is 1, voxel 8 0.45 (0.5 is crossed at x = 7.91), then a
        // gentle fall: only the first macro-cell (x 0..8) reaches 0.5.
        const double s = x <= 7 ? 1.0 : 0.45 - (x - 8) * 0.01;
        v[(std::size_t(z) * ny + y) * nx + x] = float(s);
      }
  const Volume volume = Volume::from_floats({nx, ny, nz}, {1, 1, 1}, {0, 0, 0}, v);
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, 0.0}, {1.0, 0.0}},
                            {{0.5, 0.6, {1, 0.5, 0}}});
  for (double azimuth : {90.0, -90.0})
    for (int lanes : {1, 16}) {
      Camera camera;
      camera.azimuth_deg = azimuth;
      camera.projection = Projection::Orthographic;
      RenderSettings settings;
      settings.width = settings.height = 16;
      settings.termination_opacity = 1.0;
      settings.classification = Classification::Post;
      // Boundaries every 0.45 voxels from x = 0: the first look past the
      // first cell is at 8.1, while the sample before it is at 7.875, before
      // the crossing.
      settings.step_voxels = 0.45;
      const auto [plain, plain_samples, skipped, skipped_samples] =
          render_both(volume, tf, camera, settings, lanes);
      ASSERT_GT(test::max_alpha(plain), 0.3);
      const test::Difference d = test::compare(plain, skipped, 1e-5);
      EXPECT_LT(d.max_abs, 1e-5) << "azimuth " << azimuth << ", " << lanes
                                 << " lanes: " << d.describe();
    }
}

// After a jump the march re-takes the sample it carries at the boundary
// where it resumes. Left stale (the value from before the jump), the first
// segment after an empty stretch would run from a value the ray left cells
// ago: under the standard integral the segment's length is then spread
// over the wrong values (less attenuation), and an isosurface in it is
// placed wrongly (its depth). The ramp climbs along the rays (orthographic,
// along +x) out of empty macro-cells (8 voxels: the empty cube ends at
// voxel 24, t = 24/47 = 0.511) into attenuation from t = 0.522 (just past
// the skip margin) with an isosurface at 0.527, so the segment straddling
// the cube's face (step 1.7: boundary 23.8 to 25.5) holds both. Skipping
// changes nothing: not the image, shaded or not, and not the depth
// (mutant skip_no_resample).
TEST(EmptySpaceSkipping, TheSampleAfterAJumpIsRetaken) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 48);
  const TransferFunction tf({{0.0, {0.9, 0.2, 0.1}}, {1.0, {0.1, 0.4, 0.9}}},
                            {{0.0, 0.0}, {0.522, 0.0}, {0.53, 40.0}, {1.0, 40.0}},
                            {{0.527, 0.5, {1.0, 1.0, 0.2}}});
  ASSERT_EQ(detail::macro_cell_size(volume.dims()), 8);
  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.azimuth_deg = -90.0;  // from -x: s rises along the rays
  camera.zoom = 2.0;
  RenderSettings settings;
  settings.width = settings.height = 12;
  settings.termination_opacity = 1.0;
  settings.depth_threshold = 0.3;
  settings.step_voxels = 1.7;
  struct Mode {
    Integral integral;
    Classification classification;
  };
  // Post-classification carries its last sample only for the isosurfaces,
  // which the scale-invariant integral alone has.
  for (const Mode mode : {Mode{Integral::Standard, Classification::Preintegrated},
                          Mode{Integral::ScaleInvariant, Classification::Preintegrated},
                          Mode{Integral::ScaleInvariant, Classification::Post}}) {
    for (Shading shading : {Shading::None, Shading::Phong}) {
      settings.integral = mode.integral;
      settings.shading = shading;
      settings.classification = mode.classification;
      const std::string label = std::string(to_string(mode.integral)) + " " +
                                to_string(mode.classification) + " " + to_string(shading);
      expect_no_change_with_depth(volume, tf, camera, settings, label, 100);
    }
  }
}

// The same re-take where the profile is not a line, so a linear
// continuation from a stale sample puts the crossing elsewhere. Along +x
// the value wanders (0.05..0.35, with y too: at the entry its gradient
// points across the rays) over x 0..17, then climbs as one line,
// 0.46 + 0.075 (x - 24), from x = 18 through the isosurface at 0.5
// (x = 24.53) to 1. The macro-cells up to x = 24 are empty (attenuation
// only from 0.6); for some of the steps (1.7, 2.9) the crossing lies between
// the boundary where the march resumes and the first sample after it. The
// line holds that sample, the re-taken one and the last one before them,
// so skipping changes no pixel and no depth. Left stale, the carried sample
// is the one where the ray entered (x ~ 0, off the line, its gradient along
// y): the crossing moves towards the entry (the depth) and its normal tilts
// (the Phong image) (mutant: post_restart a no-op, which the straight ramp
// of TheSampleAfterAJumpIsRetaken cannot tell).
TEST(EmptySpaceSkipping, TheSampleAfterAJumpIsRetakenOffALine) {
  const int nx = 48, ny = 12, nz = 12;
  std::vector<float> v(std::size_t(nx) * ny * nz);
  const double pi = 3.14159265358979;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const double wander = 0.2 + 0.15 * std::cos(pi * x / 6.0) * y / (ny - 1);
        const double line = std::min(1.0, 0.46 + 0.075 * (x - 24));
        v[(std::size_t(z) * ny + y) * nx + x] = float(x < 18 ? wander : line);
      }
  const Volume volume = Volume::from_floats({nx, ny, nz}, {1, 1, 1}, {0, 0, 0}, v);
  ASSERT_EQ(detail::macro_cell_size(volume.dims()), 8);
  const TransferFunction tf({{0.0, {0.9, 0.2, 0.1}}, {1.0, {0.1, 0.4, 0.9}}},
                            {{0.0, 0.0}, {0.6, 0.0}, {0.8, 3.0}, {1.0, 3.0}},
                            {{0.5, 0.6, {1.0, 1.0, 0.2}}}, std::make_pair(0.0, 1.0));
  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.azimuth_deg = -90.0;  // from -x: through the wandering part, then up the line
  camera.zoom = 4.0;           // the 12 x 12 face fills most of the image
  RenderSettings settings;
  settings.width = settings.height = 12;
  settings.termination_opacity = 1.0;
  settings.depth_threshold = 0.3;
  settings.integral = Integral::ScaleInvariant;  // post-classified isosurfaces
  settings.classification = Classification::Post;
  for (double step : {1.3, 1.7, 2.1, 2.5, 2.9})
    for (Shading shading : {Shading::None, Shading::Phong}) {
      settings.step_voxels = step;
      settings.shading = shading;
      const std::string label = "step " + std::to_string(step) + " " + to_string(shading);
      expect_no_change_with_depth(volume, tf, camera, settings, label, 80);
    }
}
