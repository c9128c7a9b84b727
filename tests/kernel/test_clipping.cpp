// Clipping planes, crop boxes and the depth output of the ray-march kernel
// (docs/api.md, "Clipping" and "Depth"): against closed forms (a sphere cut
// through its centre shows exactly alpha0; the depth of a sphere's front
// surface; the depth where a uniform medium reaches the threshold; the
// maximum of a ramp on a clipped ray and where it lies), and against the CPU
// reference, which clips and records depth on its own (host/render/reference.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <clrender/renderer.hpp>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <sstream>
#include <tuple>

#include "analytic.hpp"
#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The sphere field's isosurface 0.5: the sphere of radius 0.5 about
// (0.25, 0, 0) (world = the field's native coordinates for from_field).
const glm::dvec3 kCentre(0.25, 0.0, 0.0);
constexpr double kRadius = 0.5;

Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera,
             const RenderSettings& settings, int lanes = 0, bool skipping = true) {
  RenderTuning tuning;
  tuning.rays_per_item = lanes;
  tuning.empty_space_skipping = skipping;
  return test::render_image(volume, tf, camera, settings, tuning);
}

Camera view(double azimuth, double elevation, Projection projection) {
  Camera c;
  c.azimuth_deg = azimuth;
  c.elevation_deg = elevation;
  c.projection = projection;
  c.zoom = projection == Projection::Orthographic ? 2.0 : 1.6;
  return c;
}

// Distance from the line o + x u (u unit) to point p, and the distance along
// it of the point nearest p.
double line_distance(glm::dvec3 o, glm::dvec3 u, glm::dvec3 p, double& along) {
  along = glm::dot(p - o, u);
  return glm::length(p - o - along * u);
}

std::string pixel(int x, int y) {
  return "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")";
}

using SphereCase = std::tuple<Classification, FieldEvaluation, Projection, int /*lanes*/>;
class ClippedSphere : public ::testing::TestWithParam<SphereCase> {};

// The sphere cut through its centre by a plane facing the camera, seen
// along the plane's normal: keeping the far half, each ray enters on the
// plane inside the sphere and crosses the surface once on its way out;
// keeping the near half, it crosses once on its way in and ends on the
// plane. Either way exactly alpha0 inside the disc (scale-invariant: one
// crossing, whatever its gradient), and nothing outside the sphere.
TEST_P(ClippedSphere, ShowsExactlyAlpha0InsideTheDisc) {
  const auto [classification, eval, projection, lanes] = GetParam();
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 48);
  const double alpha0 = 0.35;
  const TransferFunction tf = TransferFunction::isosurfaces_only({{0.5, alpha0, {1.0, 0.5, 0.2}}});
  RenderSettings settings;
  settings.width = settings.height = 40;
  settings.classification = classification;
  settings.field_evaluation = eval;
  settings.termination_opacity = 1.0;
  const Camera camera = view(31.0, 17.0, projection);
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
  // Orthographic rays run along the normal; perspective ones are within
  // the field of view of it, and still cross the cut sphere once.
  const glm::dvec3 n = -glm::normalize(frame.forward);  // towards the viewer
  for (bool keep_far : {true, false}) {
    SCOPED_TRACE(keep_far ? "far half kept" : "near half kept");
    const double sign = keep_far ? 1.0 : -1.0;
    settings.clip_planes = {{sign * n, sign * glm::dot(n, kCentre)}};
    const Image img = render(volume, tf, camera, settings, lanes);
    int inside = 0, outside = 0;
    for (int y = 0; y < img.height; ++y) {
      for (int x = 0; x < img.width; ++x) {
        glm::dvec3 o, u;
        frame.ray(x, y, img.width, img.height, o, u);
        double along;
        const double r = line_distance(o, u, kCentre, along);
        const float a = img.at(x, y).a;
        if (r < 0.8 * kRadius) {
          ASSERT_NEAR(a, alpha0, 2e-6) << pixel(x, y);
          ++inside;
        } else if (r > 1.1 * kRadius) {
          ASSERT_EQ(a, 0.0f) << pixel(x, y);
          ++outside;
        }
      }
    }
    EXPECT_GT(inside, 150);
    EXPECT_GT(outside, 150);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, ClippedSphere,
    ::testing::Combine(::testing::Values(Classification::Preintegrated, Classification::Post),
                       ::testing::Values(FieldEvaluation::Grid, FieldEvaluation::Analytic),
                       ::testing::Values(Projection::Orthographic, Projection::Perspective),
                       ::testing::Values(1, 16)),
    [](const auto& info) {
      std::ostringstream os;
      os << to_string(std::get<0>(info.param)) << "_" << to_string(std::get<1>(info.param)) << "_"
         << (std::get<2>(info.param) == Projection::Perspective ? "perspective" : "orthographic")
         << "_" << std::get<3>(info.param);
      return os.str();
    });

using DepthCase = std::tuple<Classification, Projection>;
class SphereDepth : public ::testing::TestWithParam<DepthCase> {};

// An isosurface of opacity 0.8 reaches the threshold 0.5 where the ray
// first crosses it: the depth is that of the sphere's front surface,
// (x of the crossing) times u . forward, within half a step.
TEST_P(SphereDepth, IsTheFrontSurfaceWithinHalfAStep) {
  const auto [classification, projection] = GetParam();
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 48);
  const TransferFunction tf = TransferFunction::isosurfaces_only({{0.5, 0.8, {1.0, 1.0, 1.0}}});
  RenderSettings settings;
  settings.width = settings.height = 40;
  settings.classification = classification;
  const Camera camera = view(-23.0, 28.0, projection);
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
  const glm::dvec3 forward = glm::normalize(frame.forward);
  for (double step : {0.5, 1.5}) {
    settings.step_voxels = step;
    const double d = step * volume.spacing().x;
    const Image img = render(volume, tf, camera, settings);
    ASSERT_EQ(img.depth.size(), std::size_t(img.width * img.height));
    double worst = 0.0;
    int hits = 0, misses = 0;
    for (int y = 0; y < img.height; ++y) {
      for (int x = 0; x < img.width; ++x) {
        glm::dvec3 o, u;
        frame.ray(x, y, img.width, img.height, o, u);
        double along;
        const double r = line_distance(o, u, kCentre, along);
        const float z = img.depth[std::size_t(y) * img.width + x];
        if (r < 0.9 * kRadius) {
          const double x_hit = along - std::sqrt(kRadius * kRadius - r * r);
          const double expected = x_hit * glm::dot(u, forward);
          ASSERT_TRUE(std::isfinite(z)) << pixel(x, y);
          worst = std::max(worst, std::abs(z - expected));
          ++hits;
        } else if (r > 1.1 * kRadius) {
          ASSERT_EQ(z, float(kInf)) << pixel(x, y);
          ++misses;
        }
      }
    }
    EXPECT_GT(hits, 150);
    EXPECT_GT(misses, 150);
    EXPECT_LT(worst, 0.5 * d) << "step " << step;
    RecordProperty("worst_depth_error_step_" + std::to_string(int(10 * step)),
                   std::to_string(worst / d) + " d");
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, SphereDepth,
    ::testing::Combine(::testing::Values(Classification::Preintegrated, Classification::Post),
                       ::testing::Values(Projection::Orthographic, Projection::Perspective)),
    [](const auto& info) {
      return std::string(to_string(std::get<0>(info.param))) + "_" +
             (std::get<1>(info.param) == Projection::Perspective ? "perspective" : "orthographic");
    });

// A uniform medium (standard integral, constant attenuation tau per unit
// length) reaches opacity A at distance -ln(1 - A) / tau past where the ray
// enters it, here the clipping plane z <= 0.3 or the box; the depth within
// the table's and float's rounding, for several thresholds.
TEST(UniformMediumDepth, IsWhereTheOpacityReachesTheThreshold) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 24);
  const double tau = 2.0;
  const TransferFunction tf({{0.0, {0.5, 0.5, 0.5}}, {1.0, {0.5, 0.5, 0.5}}},
                            {{0.0, tau}, {1.0, tau}});
  RenderSettings settings;
  settings.width = settings.height = 24;
  settings.integral = Integral::Standard;
  settings.termination_opacity = 1.0;
  const Camera camera = view(0.0, 0.0, Projection::Orthographic);  // down -z
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
  Renderer renderer = test::make_renderer(volume, tf);  // one standard 3D table for all
  for (Classification c : {Classification::Post, Classification::Preintegrated}) {
    settings.classification = c;
    for (bool clipped : {false, true}) {
      settings.clip_planes.clear();
      if (clipped) settings.clip_planes.push_back({{0.0, 0.0, 2.0}, 0.6});  // z <= 0.3
      const double entry_z = clipped ? 0.3 : 1.0;
      for (double A : {0.25, 0.5, 0.9}) {
        settings.depth_threshold = A;
        const Image img = renderer.render(camera, settings);
        int hits = 0;
        for (int y = 0; y < img.height; ++y) {
          for (int x = 0; x < img.width; ++x) {
            glm::dvec3 o, u;
            frame.ray(x, y, img.width, img.height, o, u);
            double x0, x1;
            if (!test::ray_box(o, u, volume.box_min(), volume.box_max(), x0, x1)) continue;
            const double expected = (o.z - entry_z) - std::log(1.0 - A) / tau;
            const float z = img.depth[std::size_t(y) * img.width + x];
            ASSERT_NEAR(z, expected, 2e-4 * expected)
                << to_string(c) << (clipped ? " clipped" : "") << " A = " << A << " "
                << pixel(x, y);
            ++hits;
          }
        }
        EXPECT_GT(hits, 100);
      }
    }
  }
}

// Blend modes on the ramp s = (x + 1) / 2 seen along -x, clipped to
// x <= 0.4 and cropped to y, z in [-0.5, 0.6]: the maximum is at the plane
// (0.7), the minimum at the box's far face (0), the mean their average;
// the depth of max and mean is the plane's, of min the far face's. Rays
// outside the crop box miss (value NaN, alpha 0, depth +inf).
TEST(ClippedBlend, RampExtremesAndTheirDepths) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 20);
  const TransferFunction tf({{0.0, {0.2, 0.2, 0.9}}, {1.0, {0.9, 0.2, 0.2}}},
                            {{0.0, 0.0}, {1.0, 3.0}});
  RenderSettings settings;
  settings.width = settings.height = 26;
  settings.clip_planes = {{{1.0, 0.0, 0.0}, 0.4}};
  settings.crop = CropBox{{-5.0, -0.5, -0.5}, {5.0, 0.6, 0.6}};
  const Camera camera = view(90.0, 0.0, Projection::Orthographic);  // from +x
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
  struct Expect {
    Blend blend;
    double value, depth_x;  // the value and the x where it lies
  };
  for (const Expect e : {Expect{Blend::Max, 0.7, 0.4}, Expect{Blend::Min, 0.0, -1.0},
                         Expect{Blend::Average, 0.35, 0.4}}) {
    settings.blend = e.blend;
    for (int lanes : {1, 16}) {
      const Image img = render(volume, tf, camera, settings, lanes);
      int hits = 0, misses = 0;
      for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
          glm::dvec3 o, u;
          frame.ray(x, y, img.width, img.height, o, u);
          const std::size_t i = std::size_t(y) * img.width + x;
          const bool in_crop = std::abs(o.y - 0.05) < 0.55 && std::abs(o.z - 0.05) < 0.55;
          const bool near_edge =
              std::abs(std::abs(o.y - 0.05) - 0.55) < 1e-3 || std::abs(std::abs(o.z - 0.05) - 0.55) < 1e-3;
          if (near_edge) continue;
          if (!in_crop) {
            ASSERT_TRUE(std::isnan(img.value[i])) << to_string(e.blend) << " " << pixel(x, y);
            ASSERT_EQ(img.rgba[4 * i + 3], 0.0f);
            ASSERT_EQ(img.depth[i], float(kInf));
            ++misses;
            continue;
          }
          ASSERT_NEAR(img.value[i], e.value, 2e-6) << to_string(e.blend) << " " << pixel(x, y);
          ASSERT_NEAR(img.depth[i], o.x - e.depth_x, 1e-5) << to_string(e.blend) << " " << pixel(x, y);
          ++hits;
        }
      }
      EXPECT_GT(hits, 100);
      EXPECT_GT(misses, 100);
    }
  }
}

// Clipping planes and a crop box through the Coulomb field at an oblique
// perspective view, every integral and classification with isosurfaces,
// against the reference, within the tolerances of the unclipped comparison
// (test_raymarch.cpp); the depth wherever both reach the threshold well
// away from it. Lanes and empty-space skipping change nothing.
using VsReferenceCase = std::tuple<Integral, Classification>;
class ClippedVsReference : public ::testing::TestWithParam<VsReferenceCase> {};

TEST_P(ClippedVsReference, AgreesAndSkippingAndLanesChangeNothing) {
  const auto [integral, classification] = GetParam();
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Coulomb}, 40);
  const TransferFunction tf(
      {{0.0, {0.1, 0.2, 0.9}}, {0.5, {0.9, 0.9, 0.2}}, {1.0, {0.9, 0.1, 0.1}}},
      {{0.0, 0.0}, {0.05, 6.0}, {0.2, 2.0}, {0.3, 0.0}},
      {{volume.value_min() + 0.35 * (volume.value_max() - volume.value_min()), 0.4,
        {0.2, 0.9, 0.3}}});
  RenderSettings settings;
  settings.width = settings.height = 36;
  settings.integral = integral;
  settings.classification = classification;
  settings.table_size = integral == Integral::ScaleInvariant ? 1024 : 256;
  settings.termination_opacity = 1.0;
  settings.clip_planes = {{{0.3, -1.0, 0.2}, 0.1}, {{-1.0, 0.1, 0.4}, 0.45}};
  settings.crop = CropBox{{-0.8, -0.9, -0.6}, {0.7, 0.75, 0.85}};
  const Camera camera = view(35.0, 20.0, Projection::Perspective);
  const Image gpu = render(volume, tf, camera, settings, 16, true);
  const Image ref = render_reference(volume, tf, camera, settings);
  ASSERT_GT(test::max_alpha(ref), 0.05) << "test scene is blank";
  const double tol = classification == Classification::Post ? 5e-4 : 5e-3;
  const test::Difference diff = test::compare(gpu, ref, tol / 2);
  EXPECT_LT(diff.max_abs, tol) << diff.describe();
  EXPECT_LT(diff.fail_fraction, 0.01) << diff.describe();

  // The clipping did cut: the unclipped image differs.
  RenderSettings whole = settings;
  whole.clip_planes.clear();
  whole.crop.reset();
  EXPECT_GT(test::compare(render(volume, tf, camera, whole), gpu).max_abs, 0.05);

  const double d = settings.step_voxels * volume.spacing().x;
  int compared = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < gpu.depth.size(); ++i) {
    const double a = ref.rgba[4 * i + 3];
    if (std::abs(a - settings.depth_threshold) < 0.02) continue;  // depth ill-conditioned
    ASSERT_EQ(std::isinf(gpu.depth[i]), std::isinf(ref.depth[i])) << "pixel " << i;
    if (std::isinf(ref.depth[i])) continue;
    worst = std::max(worst, std::abs(double(gpu.depth[i]) - ref.depth[i]));
    ++compared;
  }
  EXPECT_GT(compared, 50);
  EXPECT_LT(worst, 0.25 * d);
  RecordProperty("worst_depth_difference", std::to_string(worst / d) + " d");

  for (const auto& [lanes, skipping] : {std::pair{1, true}, std::pair{16, false}}) {
    const Image other = render(volume, tf, camera, settings, lanes, skipping);
    EXPECT_LT(test::compare(other, gpu).max_abs, 2e-5) << lanes << " lanes, skipping " << skipping;
    for (std::size_t i = 0; i < gpu.depth.size(); ++i) {
      if (std::isinf(gpu.depth[i])) {
        ASSERT_TRUE(std::isinf(other.depth[i]));
      } else {
        ASSERT_NEAR(other.depth[i], gpu.depth[i], 1e-4);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Modes, ClippedVsReference,
    ::testing::Combine(::testing::Values(Integral::ScaleInvariant, Integral::Standard),
                       ::testing::Values(Classification::Preintegrated, Classification::Post)),
    [](const auto& info) {
      return std::string(to_string(std::get<0>(info.param))) == "scale-invariant"
                 ? std::string("scale_invariant_") + to_string(std::get<1>(info.param))
                 : std::string("standard_") + to_string(std::get<1>(info.param));
    });

// Empty-space skipping stays exact under clipping on a voxel grid with
// empty regions (the sphere's outside, an isosurface and a narrow band):
// identical images with and without it, blend max included.
TEST(ClippedSkipping, IsExact) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 40);
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}, {1.0, {1.0, 0.5, 0.0}}},
                            {{0.0, 0.0}, {0.3, 0.0}, {0.32, 20.0}, {0.34, 0.0}, {1.0, 0.0}},
                            {{0.5, 0.5, {0.2, 0.4, 1.0}}});
  RenderSettings settings;
  settings.width = settings.height = 32;
  settings.clip_planes = {{{0.2, 0.1, 1.0}, 0.05}};
  settings.crop = CropBox{{-0.6, -1.0, -0.7}, {0.9, 0.5, 1.0}};
  const Camera camera = view(40.0, 25.0, Projection::Perspective);
  for (Classification c : {Classification::Preintegrated, Classification::Post}) {
    for (Blend b : {Blend::Composite, Blend::Max}) {
      settings.classification = c;
      settings.blend = b;
      const Image on = render(volume, tf, camera, settings, 16, true);
      const Image off = render(volume, tf, camera, settings, 16, false);
      if (b == Blend::Composite) ASSERT_GT(test::max_alpha(on), 0.05);
      EXPECT_LT(test::compare(on, off).max_abs, 1e-6) << to_string(c) << " " << to_string(b);
      ASSERT_EQ(on.value.size(), off.value.size());
      int values = 0;
      for (std::size_t i = 0; i < on.value.size(); ++i) {
        if (std::isnan(off.value[i])) {
          ASSERT_TRUE(std::isnan(on.value[i]));
        } else {
          ASSERT_NEAR(on.value[i], off.value[i], 1e-6);
          ++values;
        }
      }
      if (b == Blend::Max) EXPECT_GT(values, 100);
    }
  }
}

}  // namespace
