// Empty-space skipping must change no pixel (beyond float rounding) while
// taking fewer samples.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <tuple>

#include "device_fixture.hpp"
#include "image_compare.hpp"
#include "render/empty_space.hpp"

using namespace clrender;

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
  Renderer renderer(test::shared_device());
  renderer.set_volume(volume);
  renderer.set_transfer_function(tf);
  settings.empty_space_skipping = false;
  const Image plain = renderer.render(camera, settings);
  const auto plain_samples = renderer.last_stats().samples;
  settings.empty_space_skipping = true;
  const Image skipped = renderer.render(camera, settings);
  const auto skipped_samples = renderer.last_stats().samples;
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
