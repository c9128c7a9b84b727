// Shading and silhouettes: kernels against the CPU reference for every
// shading x silhouette x classification combination.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <tuple>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

using ShadeCase = std::tuple<Shading, Silhouette, Classification>;
class ShadingVsReference : public ::testing::TestWithParam<ShadeCase> {};

TEST_P(ShadingVsReference, AgreesWithinTolerance) {
  const auto [shading, silhouette, classification] = GetParam();
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 40);
  // A soft continuous part and two isosurfaces.
  const double lo = volume.value_min(), hi = volume.value_max();
  const TransferFunction tf({{0.0, {0.2, 0.4, 0.9}}, {1.0, {0.9, 0.5, 0.2}}},
                            {{0.0, 0.0}, {0.55, 0.0}, {0.7, 3.0}, {1.0, 0.5}},
                            {{lo + 0.45 * (hi - lo), 0.35, {1.0, 0.3, 0.2}},
                             {lo + 0.3 * (hi - lo), 0.6, {0.2, 0.8, 0.3}}});
  Camera camera;
  camera.azimuth_deg = 35.0;
  camera.elevation_deg = 25.0;
  RenderSettings settings;
  settings.width = settings.height = 32;
  settings.classification = classification;
  settings.shading = shading;
  settings.silhouette = silhouette;
  settings.field_evaluation = FieldEvaluation::Analytic;
  settings.table_size = 1024;
  settings.termination_opacity = 1.0;
  // A key light in front and a back light, so reflection and transmission
  // both occur.
  settings.lights = {{{0.4, 0.5, 1.0}, {1.0, 1.0, 1.0}, 0.8, true},
                     {{-0.3, 0.2, -1.0}, {1.0, 0.9, 0.8}, 0.6, true}};
  const test::RenderedAndReference r = test::render_and_reference(volume, tf, camera, settings);
  ASSERT_GT(test::max_alpha(r.reference), 0.3);
  // Tolerances as for unshaded rendering (test_raymarch.cpp), widened for
  // the float pow() of specular terms and silhouettes.
  const double max_abs = classification == Classification::Post ? 2e-3 : 6e-3;
  EXPECT_TRUE(test::matches(r.image, r.reference, {max_abs / 2, max_abs, max_abs / 20}));
}

INSTANTIATE_TEST_SUITE_P(
    Combinations, ShadingVsReference,
    ::testing::Combine(::testing::Values(Shading::None, Shading::Phong, Shading::Transmissive,
                                         Shading::TransmissiveDiffuse),
                       ::testing::Values(Silhouette::Off, Silhouette::Exact, Silhouette::Approx),
                       ::testing::Values(Classification::Post, Classification::Preintegrated)));

TEST(ShadingVsReference, StandardIntegralShadedAgrees) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 32);
  const TransferFunction tf({{0.0, {0.2, 0.4, 0.9}}, {1.0, {0.9, 0.5, 0.2}}},
                            {{0.0, 0.0}, {0.55, 0.0}, {0.7, 6.0}, {1.0, 1.0}});
  Camera camera;
  camera.azimuth_deg = -20.0;
  RenderSettings settings;
  settings.width = settings.height = 24;
  settings.integral = Integral::Standard;
  settings.shading = Shading::Transmissive;
  settings.field_evaluation = FieldEvaluation::Analytic;
  settings.termination_opacity = 1.0;
  Renderer renderer = test::make_renderer(volume, tf);
  for (Classification c : {Classification::Post, Classification::Preintegrated}) {
    settings.classification = c;
    const Image gpu = renderer.render(camera, settings);
    const Image ref = render_reference(volume, tf, camera, settings);
    ASSERT_GT(test::max_alpha(ref), 0.2);
    EXPECT_TRUE(test::matches(gpu, ref, {1e-3, 6e-3})) << to_string(c);
  }
}
