// The CPU reference renderer against analytic answers (rung 2 of the oracle
// ladder): if these hold, the reference can judge the kernels.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>

#include "analytic.hpp"

using namespace clrender;
using clrender::test::ray_box;

namespace {

struct Scene {
  Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 17);
  Camera camera;
  RenderSettings settings;
  Scene() {
    camera.projection = Projection::Orthographic;
    camera.azimuth_deg = 30.0;
    camera.elevation_deg = 20.0;
    settings.width = settings.height = 24;
    settings.termination_opacity = 1.0;
  }
};

}  // namespace

class ReferenceConstantTf : public ::testing::TestWithParam<FieldEvaluation> {};

TEST_P(ReferenceConstantTf, ScaleInvariantOpacityIsOneMinusExpOfTotalVariation) {
  // docs/theory.md §2.4 on the ramp s = (x + 1) / 2: the variation along a ray is
  // |x_exit - x_entry| / 2 (the domain is [0, 1], the value range).
  Scene sc;
  sc.settings.field_evaluation = GetParam();
  const double c = 3.0;
  const glm::dvec3 rgb(0.2, 0.6, 0.9);
  const Image img =
      render_reference(sc.volume, TransferFunction::constant(rgb, c), sc.camera, sc.settings);
  const RayFrame f = make_ray_frame(sc.camera, sc.volume.box_min(), sc.volume.box_max(), 1.0);
  int hits = 0;
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 24; ++x) {
      glm::dvec3 o, u;
      f.ray(x, y, 24, 24, o, u);
      double x0, x1;
      double expected = 0.0;
      if (ray_box(o, u, sc.volume.box_min(), sc.volume.box_max(), x0, x1)) {
        expected = 1.0 - std::exp(-c * std::abs(u.x) * (x1 - x0) / 2.0);
        ++hits;
      }
      EXPECT_NEAR(img.at(x, y).a, expected, 1e-6) << x << "," << y;
      EXPECT_NEAR(img.at(x, y).g, 0.6 * expected, 1e-6);
    }
  }
  EXPECT_GT(hits, 200);
}

TEST_P(ReferenceConstantTf, StandardOpacityIsOneMinusExpOfPathLength) {
  Scene sc;
  sc.settings.field_evaluation = GetParam();
  sc.settings.integral = Integral::Standard;
  const double tau = 0.7;
  const Image img = render_reference(sc.volume, TransferFunction::constant({1, 1, 1}, tau),
                                     sc.camera, sc.settings);
  const RayFrame f = make_ray_frame(sc.camera, sc.volume.box_min(), sc.volume.box_max(), 1.0);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 24; ++x) {
      glm::dvec3 o, u;
      f.ray(x, y, 24, 24, o, u);
      double x0, x1;
      const double expected = ray_box(o, u, sc.volume.box_min(), sc.volume.box_max(), x0, x1)
                                  ? 1.0 - std::exp(-tau * (x1 - x0))
                                  : 0.0;
      EXPECT_NEAR(img.at(x, y).a, expected, 1e-6);  // stored as float
    }
  }
}

INSTANTIATE_TEST_SUITE_P(GridAndAnalytic, ReferenceConstantTf,
                         ::testing::Values(FieldEvaluation::Grid, FieldEvaluation::Analytic));

TEST(Reference, ScaleInvariantImageIgnoresSpacingScaleStandardDoesNot) {
  Scene sc;
  sc.camera.projection = Projection::Perspective;
  sc.volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 20);
  const TransferFunction tf = TransferFunction::default_for_volume();
  for (Integral integral : {Integral::ScaleInvariant, Integral::Standard}) {
    sc.settings.integral = integral;
    const Image a = render_reference(sc.volume, tf, sc.camera, sc.settings);
    const Image b = render_reference(sc.volume.scaled(10.0), tf, sc.camera, sc.settings);
    double max_diff = 0.0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) {
      max_diff = std::max(max_diff, double(std::abs(a.rgba[i] - b.rgba[i])));
    }
    if (integral == Integral::ScaleInvariant) {
      EXPECT_LT(max_diff, 1e-6);
    } else {
      EXPECT_GT(max_diff, 0.1);
    }
  }
}

TEST(Reference, MarschnerLobbConstantTfMatchesTotalVariationOfTheField) {
  // §8.3 on a non-monotone field: the post-classified integral with a fine
  // step converges to 1 - exp(-c V) with V measured on the closed form.
  Scene sc;
  sc.volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 33);
  sc.settings.field_evaluation = FieldEvaluation::Analytic;
  sc.settings.step_voxels = 0.05;
  sc.settings.width = sc.settings.height = 8;
  const double c = 0.8;
  const auto [lo, hi] = std::make_pair(sc.volume.value_min(), sc.volume.value_max());
  const Image img =
      render_reference(sc.volume, TransferFunction::constant({1, 1, 1}, c), sc.camera, sc.settings);
  const RayFrame f = make_ray_frame(sc.camera, sc.volume.box_min(), sc.volume.box_max(), 1.0);
  const ProceduralField field{FieldKind::MarschnerLobb};
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) {
      glm::dvec3 o, u;
      f.ray(x, y, 8, 8, o, u);
      double x0, x1;
      if (!ray_box(o, u, sc.volume.box_min(), sc.volume.box_max(), x0, x1)) continue;
      const double v = clrender::test::total_variation([&](glm::dvec3 p) { return field.value(p); },
                                                       o, u, x0, x1, 20000) /
                       (hi - lo);
      EXPECT_NEAR(img.at(x, y).a, 1.0 - std::exp(-c * v), 2e-3) << x << "," << y;
    }
  }
}
