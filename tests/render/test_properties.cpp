// Whole-image properties of docs/theory.md §11, held by the OpenCL renderer.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>
#include <tuple>

#include "analytic.hpp"
#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

class ScaleInvariance
    : public ::testing::TestWithParam<std::tuple<FieldEvaluation, Classification>> {};

TEST_P(ScaleInvariance, SpacingScaleLeavesScaleInvariantImageUnchanged) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Coulomb}, 48);
  const TransferFunction tf(
      {{0.0, {0.2, 0.3, 1.0}}, {0.3, {1.0, 0.2, 0.1}}},
      {{0.0, 0.0}, {0.06, 0.0}, {0.1, 8.0}, {0.2, 1.0}, {0.3, 12.0}, {0.4, 0.0}});
  Camera camera;
  camera.azimuth_deg = 20.0;
  camera.elevation_deg = 30.0;
  RenderSettings settings;
  settings.width = settings.height = 64;
  settings.field_evaluation = std::get<0>(GetParam());
  settings.classification = std::get<1>(GetParam());
  const Image base = test::render_image(volume, tf, camera, settings);
  ASSERT_GT(test::max_alpha(base), 0.3);
  for (double k : {0.1, 10.0}) {
    const Image scaled = test::render_image(volume.scaled(k), tf, camera, settings);
    // Equal up to float rounding. On the grid, the gradient is the derivative
    // of the trilinear interpolant, which jumps across cell faces; a sample
    // that lands on a face within rounding may take either side, so a few
    // isolated values may differ by up to ~1e-3 (measured: 0.02% of values).
    const test::Difference d = test::compare(base, scaled, 1e-4);
    EXPECT_LT(d.max_abs, 2e-3) << "k = " << k << ": " << d.describe();
    EXPECT_LT(d.mean_abs, 2e-6) << "k = " << k << ": " << d.describe();
    EXPECT_LT(d.fail_fraction, 0.002) << "k = " << k << ": " << d.describe();
  }
}

TEST_P(ScaleInvariance, SpacingScaleChangesStandardImage) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Coulomb}, 48);
  const TransferFunction tf({{0.0, {1, 1, 1}}}, {{0.0, 0.0}, {0.06, 0.0}, {0.1, 3.0}, {0.4, 0.0}});
  Camera camera;
  RenderSettings settings;
  settings.width = settings.height = 64;
  settings.integral = Integral::Standard;
  settings.field_evaluation = std::get<0>(GetParam());
  settings.classification = std::get<1>(GetParam());
  const Image base = test::render_image(volume, tf, camera, settings);
  for (double k : {0.1, 10.0}) {
    const Image scaled = test::render_image(volume.scaled(k), tf, camera, settings);
    EXPECT_GT(test::compare(base, scaled).max_abs, 0.1) << "k = " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(
    StorageAndClassification, ScaleInvariance,
    ::testing::Combine(::testing::Values(FieldEvaluation::Grid, FieldEvaluation::Analytic),
                       ::testing::Values(Classification::Post, Classification::Preintegrated)));

TEST(ConstantTransferFunction, OpacityIsOneMinusExpOfTotalVariationOnARamp) {
  // docs/theory.md §2.4 through the kernels: the ramp s = (x + 1) / 2 varies by
  // |x_exit - x_entry| / 2 along a ray.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 33);
  const double c = 2.5;
  Camera camera;
  camera.azimuth_deg = 50.0;
  camera.elevation_deg = -25.0;
  RenderSettings settings;
  settings.width = settings.height = 48;
  settings.termination_opacity = 1.0;
  for (Classification cl : {Classification::Post, Classification::Preintegrated}) {
    settings.classification = cl;
    const Image img =
        test::render_image(volume, TransferFunction::constant({1, 0.5, 0.25}, c), camera, settings);
    const RayFrame f = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
    double worst = 0.0;
    int hits = 0;
    for (int y = 0; y < 48; ++y) {
      for (int x = 0; x < 48; ++x) {
        glm::dvec3 o, u;
        f.ray(x, y, 48, 48, o, u);
        double x0, x1;
        double expected = 0.0;
        if (test::ray_box(o, u, volume.box_min(), volume.box_max(), x0, x1)) {
          expected = 1.0 - std::exp(-c * std::abs(u.x) * (x1 - x0) / 2.0);
          ++hits;
        }
        worst = std::max(worst, std::abs(img.at(x, y).a - expected));
        EXPECT_NEAR(img.at(x, y).g, 0.5 * img.at(x, y).a, 1e-5);
      }
    }
    EXPECT_GT(hits, 1000);
    // Post-classification is exact here (midpoint rule on a linear field).
    // Pre-integration interpolates 1 - exp(-c ds) linearly over sub-cell
    // segments; measured 1.6e-4 at n = 256 over a full-domain ramp.
    EXPECT_LT(worst, cl == Classification::Post ? 1e-4 : 4e-4) << to_string(cl);
  }
}

TEST(ConstantTransferFunction, OpacityFollowsTotalVariationOnMarschnerLobb) {
  // The same law on a non-monotone field: V is measured on the closed form.
  const ProceduralField field{FieldKind::MarschnerLobb};
  const Volume volume = Volume::from_field(field, 41);
  const double c = 0.6;
  Camera camera;
  camera.azimuth_deg = 10.0;
  camera.elevation_deg = 35.0;
  RenderSettings settings;
  settings.width = settings.height = 16;
  settings.termination_opacity = 1.0;
  settings.field_evaluation = FieldEvaluation::Analytic;
  settings.step_voxels = 0.1;
  const Image img =
      test::render_image(volume, TransferFunction::constant({1, 1, 1}, c), camera, settings);
  const RayFrame f = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
  const double range = volume.value_max() - volume.value_min();
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      glm::dvec3 o, u;
      f.ray(x, y, 16, 16, o, u);
      double x0, x1;
      if (!test::ray_box(o, u, volume.box_min(), volume.box_max(), x0, x1)) continue;
      const double v =
          test::total_variation([&](glm::dvec3 p) { return field.value(p); }, o, u, x0, x1, 20000) /
          range;
      EXPECT_NEAR(img.at(x, y).a, 1.0 - std::exp(-c * v), 3e-3) << x << "," << y;
    }
  }
}
