// Blend modes (max, min, average) of the ray-march kernel: against closed
// forms on the ramp and sphere fields, and against the CPU reference, which
// cuts rays at voxel planes and maximises / integrates each cell's cubic
// exactly in double precision (host/render/reference.cpp, written apart
// from the kernel: four samples per piece, Simpson's 3/8 rule). The kernel
// also walks the cells, recovering each piece's cubic from two Gauss-point
// samples with derivatives: on a grid both are exact up to rounding;
// closed-form fields are within len^4 max|s''''| / 864 (docs/api.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <random>
#include <sstream>

#include "analytic.hpp"
#include "device_fixture.hpp"

using namespace clrender;
using clrender::test::ray_box;

namespace {

const TransferFunction& test_tf() {
  static const TransferFunction tf({{0.0, {0.1, 0.2, 0.9}}, {1.0, {0.9, 0.1, 0.1}}},
                                   {{0.0, 0.0}, {1.0, 4.0}});
  return tf;
}

Image render_blend(const Volume& volume, const Camera& camera, RenderSettings settings, Blend blend,
                   int lanes, const TransferFunction& tf = test_tf()) {
  settings.blend = blend;
  RenderTuning tuning;
  tuning.rays_per_item = lanes;
  return test::render_image(volume, tf, camera, settings, tuning);
}

// An orbit camera off the axes.
Camera oblique(double azimuth_deg, double elevation_deg) {
  Camera camera;
  camera.azimuth_deg = azimuth_deg;
  camera.elevation_deg = elevation_deg;
  return camera;
}

// The field's native coordinates of a world point of a procedural volume.
glm::dvec3 native(const Volume& v, glm::dvec3 world) {
  const ProceduralField& f = *v.field();
  const glm::dvec3 idx = (world - v.origin()) / v.spacing();
  return f.domain_lo() + idx * (f.domain_hi() - f.domain_lo()) / glm::dvec3(v.dims() - 1);
}

// Bound on |ds/dxi| of the trilinear field (data units per world unit):
// along each axis the derivative is a blend of the cell's edge differences.
double max_gradient(const Volume& v) {
  const glm::ivec3 n = v.dims();
  glm::dvec3 g(0.0);
  for (int z = 0; z < n.z; ++z) {
    for (int y = 0; y < n.y; ++y) {
      for (int x = 0; x < n.x; ++x) {
        const double s = v.voxel(x, y, z);
        if (x + 1 < n.x) g.x = std::max(g.x, std::abs(v.voxel(x + 1, y, z) - s));
        if (y + 1 < n.y) g.y = std::max(g.y, std::abs(v.voxel(x, y + 1, z) - s));
        if (z + 1 < n.z) g.z = std::max(g.z, std::abs(v.voxel(x, y, z + 1) - s));
      }
    }
  }
  const glm::dvec3 per_world = g / v.spacing();
  return std::sqrt(glm::dot(per_world, per_world));
}

struct ValueError {
  double max_abs = 0.0;
  int compared = 0, misses_agree = 0, misses_disagree = 0;
};

ValueError compare_values(const Image& kernel, const Image& reference) {
  ValueError e;
  for (std::size_t i = 0; i < kernel.value.size(); ++i) {
    const float a = kernel.value[i], b = reference.value[i];
    if (std::isnan(a) || std::isnan(b)) {
      (std::isnan(a) && std::isnan(b) ? e.misses_agree : e.misses_disagree) += 1;
      continue;
    }
    e.max_abs = std::max(e.max_abs, std::abs(double(a) - double(b)));
    ++e.compared;
  }
  return e;
}

struct BlendCase {
  Blend blend;
  int lanes;
};
std::ostream& operator<<(std::ostream& os, const BlendCase& c) {
  return os << to_string(c.blend) << "_" << c.lanes;
}

class BlendVsReference : public ::testing::TestWithParam<BlendCase> {};

// Marschner-Lobb on a coarse grid, an oblique perspective view: segments
// cross cell faces all the time, and the field has extremes between
// samples. Grid: exact up to float rounding; measured on PoCL at most
// 5e-6 (values in [0, 1]), held to 2e-5. For scale, the error bound of
// taking the samples alone, (1/2) d max|grad s|, is about 0.07 at step 0.5.
TEST_P(BlendVsReference, ValuesWithinStatedBound) {
  const BlendCase c = GetParam();
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 24);
  const Camera camera = oblique(27.0, 19.0);
  RenderSettings settings;
  settings.width = settings.height = 29;
  for (double step : {0.5, 1.7}) {
    settings.step_voxels = step;
    const Image k = render_blend(volume, camera, settings, c.blend, c.lanes);
    settings.blend = c.blend;
    const Image ref = render_reference(volume, test_tf(), camera, settings);
    ASSERT_EQ(k.value.size(), std::size_t(settings.width * settings.height));
    const ValueError e = compare_values(k, ref);
    const double d = step * std::min({volume.spacing().x, volume.spacing().y, volume.spacing().z});
    const double bound = 0.5 * d * max_gradient(volume);
    EXPECT_GT(e.compared, 200);
    EXPECT_EQ(e.misses_disagree, 0);
    EXPECT_GT(e.misses_agree, 0);  // the corners miss the box
    EXPECT_LE(e.max_abs, 2e-5) << "step " << step << " (samples-only bound " << bound << ")";
    RecordProperty("max_abs_step_" + std::to_string(int(step * 10)), std::to_string(e.max_abs));
    // The pixel is the transfer function at the value: colour and opacity
    // follow the value (slope of tau 4, of colour 0.8 per domain).
    for (std::size_t i = 0; i < k.value.size(); ++i) {
      if (std::isnan(ref.value[i])) {
        EXPECT_EQ(k.rgba[4 * i + 3], 0.0f);
        continue;
      }
      EXPECT_NEAR(k.rgba[4 * i + 3], ref.rgba[4 * i + 3], 4.0 * e.max_abs + 1e-4);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, BlendVsReference,
                         ::testing::Values(BlendCase{Blend::Max, 1}, BlendCase{Blend::Max, 16},
                                           BlendCase{Blend::Min, 1}, BlendCase{Blend::Min, 16},
                                           BlendCase{Blend::Average, 1},
                                           BlendCase{Blend::Average, 16}),
                         [](const auto& info) {
                           std::ostringstream os;
                           os << info.param;
                           return os.str();
                         });

// The closed-form Marschner-Lobb field in the kernel: one cubic per
// segment, within len^4 max|s''''| / 864 (about 5e-3 here at step 0.5;
// measured below 1e-3) of the reference's fine cubics (pieces of d / 16).
TEST(BlendVsReferenceAnalytic, WithinTheCubicsBound) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 24);
  const Camera camera = oblique(27.0, 19.0);
  RenderSettings settings;
  settings.width = settings.height = 21;
  settings.field_evaluation = FieldEvaluation::Analytic;
  for (Blend blend : {Blend::Max, Blend::Min, Blend::Average}) {
    const Image k = render_blend(volume, camera, settings, blend, 16);
    settings.blend = blend;
    const Image ref = render_reference(volume, test_tf(), camera, settings);
    const ValueError e = compare_values(k, ref);
    EXPECT_EQ(e.misses_disagree, 0);
    EXPECT_LE(e.max_abs, 1e-3) << to_string(blend);
    RecordProperty(std::string("max_abs_") + to_string(blend), std::to_string(e.max_abs));
  }
}

// One trilinear cell with random corners, rays in every direction through
// it, one segment per ray: the field along each ray is a cubic, which the
// Hermite segment reproduces, so the maximum between the samples is found
// exactly (the ends alone miss it).
TEST(BlendMax, ExactInsideOneCell) {
  std::mt19937 rng(15);
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  std::vector<float> corners(8);
  for (float& v : corners) v = value(rng);
  corners[0] = 0.0f;
  corners[7] = 1.0f;  // the domain [0, 1]
  const Volume volume = Volume::from_floats({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, corners);
  RenderSettings settings;
  settings.width = settings.height = 24;
  settings.step_voxels = 2.0;  // longer than any ray: one segment each
  double worst = 0.0, gained = 0.0;
  for (Blend blend : {Blend::Max, Blend::Min, Blend::Average}) {
    for (double az : {20.0, 75.0, 140.0}) {
      const Camera camera = oblique(az, 35.0);
      const Image k = render_blend(volume, camera, settings, blend, 16);
      settings.blend = blend;
      const Image ref = render_reference(volume, test_tf(), camera, settings);
      worst = std::max(worst, compare_values(k, ref).max_abs);
      if (blend != Blend::Max) continue;
      // How far the true maximum lies above both ends of a ray.
      const auto s = [&](glm::dvec3 p) {
        double v = 0.0;
        for (int c = 0; c < 8; ++c) {
          const glm::dvec3 w((c & 1) ? p.x : 1.0 - p.x, (c & 2) ? p.y : 1.0 - p.y,
                             (c & 4) ? p.z : 1.0 - p.z);
          v += corners[std::size_t(c)] * w.x * w.y * w.z;
        }
        return v;
      };
      const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
      for (int py = 0; py < settings.height; ++py) {
        for (int px = 0; px < settings.width; ++px) {
          glm::dvec3 o, u;
          frame.ray(px, py, settings.width, settings.height, o, u);
          double x0, x1;
          if (!ray_box(o, u, volume.box_min(), volume.box_max(), x0, x1)) continue;
          const double ends = std::max(s(o + x0 * u), s(o + x1 * u));
          gained =
              std::max(gained, double(ref.value[std::size_t(py) * settings.width + px]) - ends);
        }
      }
    }
  }
  EXPECT_LT(worst, 2e-5);
  EXPECT_GT(gained, 0.005) << "no ray has its maximum between its ends";
}

// builtin:ramp, s = (x + 1) / 2, linear: along any ray the maximum is its
// value at one end, the minimum at the other, the mean at the middle.
TEST(BlendClosedForm, RampEndsAndMiddle) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 17);
  Camera camera = oblique(50.0, 25.0);
  camera.projection = Projection::Orthographic;
  RenderSettings settings;
  settings.width = settings.height = 21;
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);
  for (Blend blend : {Blend::Max, Blend::Min, Blend::Average}) {
    for (FieldEvaluation eval : {FieldEvaluation::Grid, FieldEvaluation::Analytic}) {
      settings.field_evaluation = eval;
      const Image k = render_blend(volume, camera, settings, blend, 16);
      int hits = 0;
      for (int py = 0; py < settings.height; ++py) {
        for (int px = 0; px < settings.width; ++px) {
          glm::dvec3 o, u;
          frame.ray(px, py, settings.width, settings.height, o, u);
          double x0, x1;
          const float got = k.value[std::size_t(py) * settings.width + px];
          if (!ray_box(o, u, volume.box_min(), volume.box_max(), x0, x1)) {
            EXPECT_TRUE(std::isnan(got));
            EXPECT_EQ(k.at(px, py).a, 0.0f);
            continue;
          }
          const auto s = [&](double x) { return 0.5 * (native(volume, o + x * u).x + 1.0); };
          const double want = blend == Blend::Max   ? std::max(s(x0), s(x1))
                              : blend == Blend::Min ? std::min(s(x0), s(x1))
                                                    : s(0.5 * (x0 + x1));
          EXPECT_NEAR(got, want, 2e-5) << to_string(blend) << " at " << px << "," << py;
          // Opacity 1 - exp(-tau(value)), tau = 4 t.
          EXPECT_NEAR(k.at(px, py).a, 1.0 - std::exp(-4.0 * want), 1e-3);
          ++hits;
        }
      }
      EXPECT_GT(hits, 100);
    }
  }
}

// builtin:sphere: s(0) = 0 is its minimum, so the minimum along the ray
// through the centre is 0 (an odd image size puts a pixel there).
TEST(BlendClosedForm, SphereMinimumThroughTheCentre) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 41);
  Camera camera;
  camera.projection = Projection::Orthographic;
  RenderSettings settings;
  settings.width = settings.height = 31;
  for (FieldEvaluation eval : {FieldEvaluation::Grid, FieldEvaluation::Analytic}) {
    settings.field_evaluation = eval;
    for (int lanes : {1, 16}) {
      const Image k = render_blend(volume, camera, settings, Blend::Min, lanes);
      EXPECT_NEAR(k.value[15 * 31 + 15], 0.0, 1e-4);
      // Off the centre the minimum is positive.
      EXPECT_GT(k.value[15 * 31 + 20], 0.05);
    }
  }
}

// Blend max and min skip macro-cells whose range cannot change the ray's
// extreme so far: the same values (up to the rounding of a cubic evaluated
// in a skipped cell, which lies below its bound), fewer samples.
TEST(BlendSkipping, MaxMinSkipCellsAndKeepTheValues) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Hydrogen}, 64);
  const Camera camera = oblique(30.0, 20.0);
  RenderSettings settings;
  settings.width = settings.height = 37;
  Renderer renderer = test::make_renderer(volume, test_tf());
  for (Blend blend : {Blend::Max, Blend::Min}) {
    settings.blend = blend;
    for (int lanes : {1, 16}) {
      RenderTuning tuning;
      tuning.rays_per_item = lanes;
      tuning.empty_space_skipping = false;
      const Image plain = renderer.render(camera, settings, tuning);
      const auto plain_samples = renderer.last_stats().samples;
      tuning.empty_space_skipping = true;
      const Image skipped = renderer.render(camera, settings, tuning);
      const auto samples = renderer.last_stats().samples;
      const std::string what = std::string(to_string(blend)) + ", " + std::to_string(lanes);
      const ValueError e = compare_values(skipped, plain);
      EXPECT_EQ(e.misses_disagree, 0) << what;
      EXPECT_LE(e.max_abs, 1e-6) << what;
      EXPECT_LT(double(samples), 0.9 * double(plain_samples)) << what;  // measured 0.73-0.84
      RecordProperty("samples_ratio_" + what.substr(0, 3) + std::to_string(lanes),
                     std::to_string(double(samples) / double(plain_samples)));
    }
  }
}

// A renderer's state from a composite render (tables, the empty-space grid
// and its empty fraction) must not leak into a blend render after it:
// compared with the same render on a fresh renderer.
TEST(BlendSkipping, AverageAfterCompositeOnOneRendererIsUnchanged) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Hydrogen}, 64);
  const TransferFunction sparse({{0.0, {0.9, 0.9, 0.9}}},
                                {{0.0, 0.0}, {0.5, 0.0}, {0.6, 8.0}, {1.0, 8.0}});
  const Camera camera = oblique(30.0, 20.0);
  RenderSettings settings;
  settings.width = settings.height = 37;
  const Image fresh = render_blend(volume, camera, settings, Blend::Average, 16, sparse);
  Renderer renderer = test::make_renderer(volume, sparse);
  renderer.render(camera, settings);
  settings.blend = Blend::Average;
  const Image after = renderer.render(camera, settings);
  const ValueError e = compare_values(after, fresh);
  EXPECT_EQ(e.misses_disagree, 0);
  EXPECT_LE(e.max_abs, 1e-6);
}

TEST(BlendSettings, CompositeHasNoValues) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 9);
  RenderSettings settings;
  settings.width = settings.height = 8;
  EXPECT_TRUE(render_blend(volume, Camera{}, settings, Blend::Composite, 16).value.empty());
}

TEST(BlendSettings, ShadingAndSilhouettesRefused) {
  RenderSettings s;
  s.blend = Blend::Max;
  s.shading = Shading::Phong;
  EXPECT_THROW(s.validate(), InputError);
  s.shading = Shading::None;
  s.silhouette = Silhouette::Exact;
  EXPECT_THROW(s.validate(), InputError);
  s.silhouette = Silhouette::Off;
  EXPECT_NO_THROW(s.validate());
  EXPECT_EQ(parse_blend("average"), Blend::Average);
  EXPECT_THROW(parse_blend("foo"), InputError);
}

}  // namespace
