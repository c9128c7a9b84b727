// Silhouettes and illumination (docs/theory.md §7, §8) against analytic answers.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

TEST(SilhouetteIdentity, ExactSilhouettesEqualGradientModulatedStandardRendering) {
  // docs/theory.md §7.3: 1 - exp(-tau_d |grad s . u| d)^g = 1 - exp(-tau_d |grad s| d),
  // i.e. standard rendering with tau_p = tau_d |grad s|. On the ramp
  // |grad t| = 0.5 per world unit everywhere, so tau_p = 0.5 tau_d.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 33);
  const std::vector<ColorPoint> colors = {{0.0, {0.1, 0.3, 0.9}}, {1.0, {0.9, 0.4, 0.1}}};
  const TransferFunction tau_d(colors, {{0.0, 0.5}, {0.4, 4.0}, {0.6, 0.2}, {1.0, 2.0}});
  const TransferFunction tau_p(colors, {{0.0, 0.25}, {0.4, 2.0}, {0.6, 0.1}, {1.0, 1.0}});
  Camera camera;
  camera.azimuth_deg = 40.0;
  camera.elevation_deg = 25.0;
  RenderSettings settings;
  settings.width = settings.height = 48;
  settings.classification = Classification::Post;
  settings.termination_opacity = 1.0;
  settings.silhouette = Silhouette::Exact;
  const Image si = test::render_image(volume, tau_d, camera, settings);
  settings.silhouette = Silhouette::Off;
  settings.integral = Integral::Standard;
  const Image standard = test::render_image(volume, tau_p, camera, settings);
  ASSERT_GT(test::max_alpha(si), 0.3);
  const test::Difference d = test::compare(si, standard);
  EXPECT_LT(d.max_abs, 1e-5) << d.describe();
  // And without silhouettes they differ (the identity is not vacuous).
  settings.integral = Integral::ScaleInvariant;
  EXPECT_GT(test::compare(test::render_image(volume, tau_d, camera, settings), standard).max_abs,
            0.05);
}

namespace {

// The sphere field's isosurface 0.5: radius 0.5 about (0.25, 0, 0). Seen
// down -z, a ray at distance r from the centre meets it twice at the same
// angle, cos(theta) = sqrt(1 - (r / 0.5)^2), so g = 1 / cos(theta).
struct Disc {
  std::vector<double> g, alpha;
};

Disc disc_profile(Silhouette mode, Classification classification, double opacity) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 48);
  const TransferFunction tf = TransferFunction::isosurfaces_only({{0.5, opacity, {1, 1, 1}}});
  Camera camera;
  camera.projection = Projection::Orthographic;
  camera.zoom = 2.0;
  RenderSettings settings;
  settings.width = settings.height = 64;
  settings.silhouette = mode;
  settings.classification = classification;
  settings.field_evaluation = FieldEvaluation::Analytic;
  settings.step_voxels = 0.25;
  settings.termination_opacity = 1.0;
  const Image img = test::render_image(volume, tf, camera, settings);
  const RayFrame f = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
  Disc out;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      glm::dvec3 o, u;
      f.ray(x, y, 64, 64, o, u);
      const double r = std::hypot(o.x - 0.25, o.y);
      if (r > 0.45) continue;  // near the rim both crossings share a segment
      out.g.push_back(1.0 / std::sqrt(1.0 - (r / 0.5) * (r / 0.5)));
      out.alpha.push_back(img.at(x, y).a);
    }
  }
  return out;
}

}  // namespace

class SilhouetteProfile : public ::testing::TestWithParam<Classification> {};

TEST_P(SilhouetteProfile, ExactModeFollowsOneMinusPowerOfOneOverCosine) {
  const Disc disc = disc_profile(Silhouette::Exact, GetParam(), 0.3);
  ASSERT_GT(disc.g.size(), 500u);
  double g_max = 1.0;
  for (std::size_t i = 0; i < disc.g.size(); ++i) {
    const double per_crossing = 1.0 - std::pow(0.7, disc.g[i]);
    const double expected = 1.0 - (1.0 - per_crossing) * (1.0 - per_crossing);
    ASSERT_NEAR(disc.alpha[i], expected, 2e-3) << "g = " << disc.g[i];
    g_max = std::max(g_max, disc.g[i]);
  }
  EXPECT_GT(g_max, 2.0);  // the radii checked reach well towards the rim
}

TEST_P(SilhouetteProfile, ApproxModeFollowsTheClampedLinearLaw) {
  // Opacity 0.5 reaches the clamp at g = 2 (r = 0.43), inside the radii checked.
  const Disc disc = disc_profile(Silhouette::Approx, GetParam(), 0.5);
  ASSERT_GT(disc.g.size(), 500u);
  bool clamped = false;
  for (std::size_t i = 0; i < disc.g.size(); ++i) {
    const double per_crossing = std::min(1.0, 0.5 * disc.g[i]);
    clamped |= per_crossing == 1.0;
    const double expected = 1.0 - (1.0 - per_crossing) * (1.0 - per_crossing);
    ASSERT_NEAR(disc.alpha[i], expected, 2e-3) << "g = " << disc.g[i];
  }
  EXPECT_TRUE(clamped) << "no radius reached the clamp (g >= 2)";
}

INSTANTIATE_TEST_SUITE_P(Classifications, SilhouetteProfile,
                         ::testing::Values(Classification::Post, Classification::Preintegrated));

namespace {

// A single planar isosurface x = 0 of the ramp, seen orthographically along
// -x (v = +x), one white light. The analytic colour of docs/theory.md §8.1.
struct PlaneScene {
  Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 17);
  Camera camera;
  RenderSettings settings;
  glm::dvec3 colour{0.8, 0.6, 0.4};
  PlaneScene() {
    camera.projection = Projection::Orthographic;
    camera.explicit_eye = true;
    camera.eye = {3, 0, 0};
    camera.look_at = {0, 0, 0};
    camera.up = {0, 1, 0};
    settings.width = settings.height = 9;
    settings.ambient = 0.2;
    settings.specular = {0.5, 0.5, 0.5};
    settings.shininess = 8.0;
  }
  glm::dvec3 centre(double opacity, glm::dvec3 light_dir, Shading shading, Classification c) {
    settings.shading = shading;
    settings.classification = c;
    settings.lights = {{light_dir, {1, 1, 1}, 1.0, false}};
    const Image img = test::render_image(
        volume, TransferFunction::isosurfaces_only({{0.5, opacity, colour}}), camera, settings);
    const glm::vec4 p = img.at(4, 4);
    EXPECT_NEAR(p.a, opacity, 1e-6);
    return {p.r, p.g, p.b};
  }
};

void expect_colour(glm::dvec3 got, glm::dvec3 want, const char* what) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], 1e-4) << what << " channel " << k;
}

}  // namespace

class PlanarIllumination : public ::testing::TestWithParam<Classification> {};

TEST_P(PlanarIllumination, LightInFrontPhongAndTransmissiveAgreeWithReflection) {
  PlaneScene sc;
  const double a = 0.4, s = std::sqrt(0.5);
  const glm::dvec3 l(s, s, 0.0);  // the viewer's side
  // I_amb a C + a C |l.n| + a C_spec (r.v)^p, with l.n = r.v = 1/sqrt(2).
  const glm::dvec3 want = a * sc.colour * (0.2 + s) + a * 0.5 * std::pow(s, 8.0) * glm::dvec3(1);
  expect_colour(sc.centre(a, l, Shading::Phong, GetParam()), want, "phong");
  expect_colour(sc.centre(a, l, Shading::Transmissive, GetParam()), want, "transmissive");
}

TEST_P(PlanarIllumination, LightBehindPhongGivesAmbientTransmissiveTransmits) {
  PlaneScene sc;
  const double s = std::sqrt(0.5);
  const glm::dvec3 l(-s, s, 0.0);  // the far side
  for (double a : {0.4, 0.7}) {
    expect_colour(sc.centre(a, l, Shading::Phong, GetParam()), 0.2 * a * sc.colour, "phong");
    // + a (1 - a) C (|l.n| + max(0, -l.v)^p), with -l.v = 1/sqrt(2).
    const glm::dvec3 want = a * sc.colour * (0.2 + (1.0 - a) * (s + std::pow(s, 8.0)));
    expect_colour(sc.centre(a, l, Shading::Transmissive, GetParam()), want, "transmissive");
    // Diffuse transmission alone: a (1 - a) C |l.n|.
    expect_colour(sc.centre(a, l, Shading::TransmissiveDiffuse, GetParam()),
                  a * sc.colour * (0.2 + (1.0 - a) * s), "transmissive-diffuse");
  }
  // Opaque and invisible surfaces transmit nothing.
  expect_colour(sc.centre(1.0, l, Shading::Transmissive, GetParam()), 0.2 * sc.colour, "opaque");
  expect_colour(sc.centre(0.0, l, Shading::Transmissive, GetParam()), glm::dvec3(0.0), "alpha 0");
}

INSTANTIATE_TEST_SUITE_P(Classifications, PlanarIllumination,
                         ::testing::Values(Classification::Post, Classification::Preintegrated));

TEST(NormalOrientation, NegatingTheFieldLeavesShadedImagesUnchanged) {
  // s -> -s flips every gradient; with the transfer function mirrored to
  // match, every shaded, silhouetted image must stay the same.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 32);
  std::vector<float> negated(volume.voxel_count());
  std::size_t i = 0;
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 32; ++j)
      for (int x = 0; x < 32; ++x) negated[i++] = -float(volume.voxel(x, j, k));
  const Volume flipped =
      Volume::from_floats(volume.dims(), volume.spacing(), volume.origin(), negated);
  const double lo = volume.value_min(), hi = volume.value_max();
  const TransferFunction tf(
      {{0.0, {0.2, 0.4, 0.9}}, {0.6, {0.9, 0.9, 0.3}}, {1.0, {0.9, 0.3, 0.1}}},
      {{0.0, 0.0}, {0.55, 0.0}, {0.7, 3.0}, {1.0, 0.5}},
      {{lo + 0.4 * (hi - lo), 0.5, {1.0, 0.3, 0.2}}});
  const TransferFunction mirrored(
      {{0.0, {0.9, 0.3, 0.1}}, {0.4, {0.9, 0.9, 0.3}}, {1.0, {0.2, 0.4, 0.9}}},
      {{0.0, 0.5}, {0.3, 3.0}, {0.45, 0.0}, {1.0, 0.0}},
      {{-(lo + 0.4 * (hi - lo)), 0.5, {1.0, 0.3, 0.2}}});
  Camera camera;
  camera.azimuth_deg = 30.0;
  camera.elevation_deg = 20.0;
  RenderSettings settings;
  settings.width = settings.height = 32;
  settings.lights = {{{0.5, 0.5, 1.0}, {1, 1, 1}, 1.0, true},
                     {{-0.4, 0.1, -1.0}, {1, 1, 1}, 0.7, true}};
  settings.termination_opacity = 1.0;
  for (Classification c : {Classification::Post, Classification::Preintegrated}) {
    for (Shading sh : {Shading::Phong, Shading::Transmissive}) {
      for (Silhouette si : {Silhouette::Off, Silhouette::Exact}) {
        settings.classification = c;
        settings.shading = sh;
        settings.silhouette = si;
        const Image a = test::render_image(volume, tf, camera, settings);
        const Image b = test::render_image(flipped, mirrored, camera, settings);
        ASSERT_GT(test::max_alpha(a), 0.3);
        const test::Difference d = test::compare(a, b, 1e-4);
        EXPECT_LT(d.max_abs, 2e-4)
            << to_string(c) << " " << to_string(sh) << " " << to_string(si) << ": " << d.describe();
      }
    }
  }
}
