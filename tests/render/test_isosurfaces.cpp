// Isosurfaces as delta peaks (docs/theory.md §6, §4.4, §11.4) through the
// OpenCL renderer, against analytic answers.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

namespace {

// The sphere field's isosurface 0.5 is the sphere of radius 0.5 centred at
// (0.25, 0, 0), and |grad s| varies threefold over it. Seen orthographically
// down -z, the rays through the disc of radius 0.5 around (0.25, 0) cross it
// twice. Returns the alphas of the pixels well inside the disc (away from
// the silhouette, where both crossings may fall into one segment).
std::vector<double> alphas_inside_disc(const Image& img, const Camera& camera, const Volume& v) {
  const RayFrame f = make_ray_frame(camera, v.box_min(), v.box_max(), 1.0);
  std::vector<double> out;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      glm::dvec3 o, u;
      f.ray(x, y, img.width, img.height, o, u);
      const glm::dvec3 world_per_unit = v.spacing() / (2.0 / (v.dims().x - 1));
      const double px = o.x / world_per_unit.x - 0.25, py = o.y / world_per_unit.y;
      if (std::hypot(px, py) < 0.42) out.push_back(img.at(x, y).a);
    }
  }
  return out;
}

Camera ortho_down_z() {
  Camera c;
  c.projection = Projection::Orthographic;
  c.zoom = 2.0;  // the view spans [-0.87, 0.87]: the disc fills a good part
  return c;
}

}  // namespace

using UniformCase = std::tuple<Classification, FieldEvaluation, double /*step*/, double /*scale*/>;
class UniformOpacity : public ::testing::TestWithParam<UniformCase> {};

TEST_P(UniformOpacity, EveryPixelCrossingTheSphereTwiceHasOneMinusSquare) {
  const auto [classification, eval, step, scale] = GetParam();
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 48).scaled(scale);
  const TransferFunction tf = TransferFunction::isosurfaces_only({{0.5, 0.3, {1.0, 0.5, 0.2}}});
  RenderSettings settings;
  settings.width = settings.height = 48;
  settings.classification = classification;
  settings.field_evaluation = eval;
  settings.step_voxels = step;
  settings.termination_opacity = 1.0;
  const Image img = test::render_image(volume, tf, ortho_down_z(), settings);
  const std::vector<double> alphas = alphas_inside_disc(img, ortho_down_z(), volume);
  ASSERT_GT(alphas.size(), 300u);
  for (double a : alphas) ASSERT_NEAR(a, 1.0 - 0.7 * 0.7, 1e-3);
  // Colour: each crossing adds opacity 0.3 of the isosurface's colour.
  const double red = img.at(24, 24).r;
  EXPECT_NEAR(red, 1.0 * (1.0 - 0.7 * 0.7), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(
    ClassificationStorageStepScale, UniformOpacity,
    ::testing::Values(UniformCase{Classification::Preintegrated, FieldEvaluation::Analytic, 0.5,
                                  1.0},
                      UniformCase{Classification::Preintegrated, FieldEvaluation::Grid, 0.5, 1.0},
                      UniformCase{Classification::Preintegrated, FieldEvaluation::Grid, 1.0, 0.1},
                      UniformCase{Classification::Preintegrated, FieldEvaluation::Grid, 0.25, 10.0},
                      UniformCase{Classification::Post, FieldEvaluation::Grid, 0.5, 1.0},
                      UniformCase{Classification::Post, FieldEvaluation::Analytic, 1.0, 10.0}));

TEST(UniformOpacity, StandardIntegralWithANarrowPeakVariesWithTheGradient) {
  // What users build today: the same isosurface as a narrow attenuation
  // peak. Its opacity follows 1 / |grad s . u|, which varies threefold.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 48);
  const TransferFunction tf = TransferFunction::isosurfaces_only({{0.5, 0.3, {1.0, 0.5, 0.2}}});
  RenderSettings settings;
  settings.width = settings.height = 48;
  settings.integral = Integral::Standard;
  settings.step_voxels = 0.25;
  settings.termination_opacity = 1.0;
  for (Classification c : {Classification::Post, Classification::Preintegrated}) {
    settings.classification = c;
    const Image img = test::render_image(volume, tf, ortho_down_z(), settings);
    const std::vector<double> alphas = alphas_inside_disc(img, ortho_down_z(), volume);
    const auto [lo, hi] = std::minmax_element(alphas.begin(), alphas.end());
    EXPECT_GT(*hi - *lo, 0.1) << to_string(c) << ": alpha spans " << *lo << " .. " << *hi;
    std::printf("standard %s: two-crossing alpha spans %.4f .. %.4f (scale-invariant: 0.51)\n",
                to_string(c), *lo, *hi);
  }
}

TEST(UniformOpacity, OpacityOneIsOpaqueAndZeroIsANoOp) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 32);
  RenderSettings settings;
  settings.width = settings.height = 32;
  const Image opaque =
      test::render_image(volume, TransferFunction::isosurfaces_only({{0.5, 1.0, {0.2, 0.4, 0.6}}}),
                         ortho_down_z(), settings);
  for (double a : alphas_inside_disc(opaque, ortho_down_z(), volume)) ASSERT_NEAR(a, 1.0, 1e-6);
  EXPECT_NEAR(opaque.at(16, 16).b, 0.6, 1e-6);  // the first crossing's colour alone
  const Image none =
      test::render_image(volume, TransferFunction::isosurfaces_only({{0.5, 0.0, {1, 1, 1}}}),
                         ortho_down_z(), settings);
  EXPECT_EQ(test::max_alpha(none), 0.0);
}

TEST(UniformOpacity, SeveralIsosurfacesInOneSegmentCompositeInCrossingOrder) {
  // Two isosurfaces closer together than one step: the nearer one (smaller
  // value, crossed first going in) must hide the farther one's colour.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 24);
  const TransferFunction tf =
      TransferFunction::isosurfaces_only({{0.50, 1.0, {1, 0, 0}}, {0.49, 1.0, {0, 0, 1}}});
  RenderSettings settings;
  settings.width = settings.height = 24;
  settings.step_voxels = 4.0;  // segments much longer than the gap
  Camera camera = ortho_down_z();
  const Image img = test::render_image(volume, tf, camera, settings);
  // Coming from outside (s decreasing) the ray crosses 0.50 first: red.
  EXPECT_NEAR(img.at(12, 12).r, 1.0, 1e-6);
  EXPECT_NEAR(img.at(12, 12).b, 0.0, 1e-6);
}

TEST(Additivity, PreintegratedImagesAgreeAcrossSteps) {
  // docs/theory.md §4.4: one table serves every step; on a smooth field the images
  // at steps 1, 0.5 and 0.25 voxels differ only by the linear-s error.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Hydrogen}, 64);
  const TransferFunction tf({{0.0, {0.2, 0.4, 1.0}}, {0.2, {1.0, 0.6, 0.2}}},
                            {{0.0, 0.0}, {0.02, 4.0}, {0.2, 8.0}, {1.0, 2.0}},
                            {{0.05, 0.4, {1, 1, 1}}});
  Camera camera;
  camera.azimuth_deg = 30.0;
  camera.elevation_deg = 25.0;
  RenderSettings settings;
  settings.width = settings.height = 48;
  settings.field_evaluation = FieldEvaluation::Analytic;
  settings.table_size = 1024;
  settings.termination_opacity = 1.0;
  settings.step_voxels = 0.25;
  const Image fine = test::render_image(volume, tf, camera, settings);
  ASSERT_GT(test::max_alpha(fine), 0.3);
  for (double step : {0.5, 1.0}) {
    settings.step_voxels = step;
    const test::Difference d =
        test::compare(test::render_image(volume, tf, camera, settings), fine, 5e-3);
    EXPECT_LT(d.max_abs, 1e-2) << "step " << step << ": " << d.describe();
    EXPECT_LT(d.mean_abs, 5e-4) << "step " << step << ": " << d.describe();
  }
}

TEST(ManyIsosurfaces, ConvergeToTheConstantTransferFunctionLikeOneOverN) {
  // docs/theory.md §6.5: N isosurfaces evenly spaced on [a, b], each of opacity
  // 1 - exp(-c (b - a) / N), tend to tau_d = c on [a, b].
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 48);
  const double a = 0.3, b = 0.7, c = 3.0;
  const double lo = volume.value_min(), hi = volume.value_max();
  const TransferFunction box({{0.0, {1, 1, 1}}},
                             {{0.0, 0.0}, {a - 1e-6, 0.0}, {a, c}, {b, c}, {b + 1e-6, 0.0}});
  Camera camera;
  camera.azimuth_deg = 20.0;
  camera.elevation_deg = 30.0;
  RenderSettings settings;
  settings.width = settings.height = 40;
  settings.field_evaluation = FieldEvaluation::Analytic;
  settings.table_size = 2048;
  settings.termination_opacity = 1.0;
  const Image target = test::render_image(volume, box, camera, settings);
  ASSERT_GT(test::max_alpha(target), 0.5);
  std::vector<double> errors;
  for (int n : {4, 8, 16, 32, 64}) {
    std::vector<Isosurface> isos;
    for (int i = 0; i < n; ++i) {
      const double x = a + (b - a) * (i + 0.5) / n;  // normalised
      isos.push_back({lo + x * (hi - lo), 1.0 - std::exp(-c * (b - a) / n), {1, 1, 1}});
    }
    const Image stack =
        test::render_image(volume, TransferFunction::isosurfaces_only(isos), camera, settings);
    errors.push_back(test::compare(stack, target).mean_abs);
  }
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double ratio = errors[i - 1] / errors[i];
    EXPECT_GT(ratio, 1.5) << "N = " << (4 << i) << ", errors " << errors[i - 1] << " -> "
                          << errors[i];
    EXPECT_LT(ratio, 3.0) << "N = " << (4 << i);
  }
  EXPECT_LT(errors.back(), 5e-3);
  std::printf("isosurface stack vs constant tau: mean |diff| N=4..64:");
  for (double e : errors) std::printf(" %.2e", e);
  std::printf("\n");
}
