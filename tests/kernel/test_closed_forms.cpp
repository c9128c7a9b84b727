// Closed forms the kernels are held to where the suite used to compare the
// renderer only with itself or with the reference's copy of its scheme
// (issue 14): the order of colours along a ray, the ray's last partial
// segment, isosurfaces in the first and last segments, and invariance of
// the scale-invariant integral under an affine map of the data values.
// Each test names the kernel mutants of tools/mutate.py it is there to kill.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>
#include <glm/geometric.hpp>
#include <sstream>
#include <tuple>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

namespace {

// The ramp s = (x + 1) / 2 seen orthographically along the x axis: from
// +x (s falls from 1 to 0 along every ray) or from -x (s rises).
Camera along_x(bool from_plus_x) {
  Camera c;
  c.projection = Projection::Orthographic;
  c.azimuth_deg = from_plus_x ? 90.0 : -90.0;
  c.zoom = 2.0;  // every ray crosses the whole box
  return c;
}

// The largest difference of any channel of any pixel from `expected`.
double worst_against(const Image& img, glm::dvec4 expected) {
  double worst = 0.0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const glm::vec4 p = img.at(x, y);
      for (int k = 0; k < 4; ++k) worst = std::max(worst, std::abs(double(p[k]) - expected[k]));
    }
  }
  return worst;
}

std::string describe(Classification c, bool from_plus_x, double step) {
  std::ostringstream os;
  os << to_string(c) << ", from " << (from_plus_x ? "+x" : "-x") << ", step " << step;
  return os.str();
}

}  // namespace

// Scale-invariant integral with constant tau_d = k and a colour linear in
// s, c(s) = c0 + (c1 - c0) s: a ray crossing the whole domain from s = a to
// s = 1 - a (a = 0 or 1) has, with xi the data distance from its entry,
//   alpha = 1 - e^-k,
//   C = int_0^1 c(s(xi)) k e^(-k xi) dxi
//     = c(a) (1 - e^-k) + (c(1 - a) - c(a)) (1 - e^-k (1 + k)) / k.
// The two views differ in colour (what is in front covers what is behind)
// and share alpha. Pre-integration is exact on a linear field at any step
// up to the table's interpolation; at steps of 2 to 4 voxels a segment
// spans a tenth to a sixth of the domain, so reading the table the wrong
// way round, or composing its cells in the wrong order, moves the colour by
// about 0.05 (mutants table_front_back_swapped, table_rows_order_reversed,
// iso_direction_inverted for the isosurface below).
TEST(Orientation, ColourOrderAlongTheRayMatchesTheClosedForm) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 24);
  const glm::dvec3 c0(1.0, 0.1, 0.0), c1(0.0, 0.3, 1.0);
  const double k = 2.5;
  const TransferFunction tf({{0.0, c0}, {1.0, c1}}, {{0.0, k}, {1.0, k}});
  RenderSettings settings;
  settings.width = settings.height = 12;
  settings.termination_opacity = 1.0;
  settings.table_size = 1024;
  const double alpha = 1.0 - std::exp(-k);
  const double first_moment = (1.0 - std::exp(-k) * (1.0 + k)) / k;
  for (bool from_plus_x : {false, true}) {
    const glm::dvec3 front = from_plus_x ? c1 : c0, back = from_plus_x ? c0 : c1;
    const glm::dvec3 rgb = front * alpha + (back - front) * first_moment;
    const glm::dvec4 expected(rgb, alpha);
    for (double step : {2.0, 3.0, 4.0}) {
      settings.step_voxels = step;
      settings.classification = Classification::Preintegrated;
      const Image pre = test::render_image(volume, tf, along_x(from_plus_x), settings);
      // The 1024-entry table's interpolation: measured 2.2e-4.
      EXPECT_LT(worst_against(pre, expected), 5e-4) << describe(settings.classification, from_plus_x, step);
      // Post-classification takes each segment's colour at its midpoint:
      // second order in the step, 0.01 at 4 voxels here.
      settings.classification = Classification::Post;
      const Image post = test::render_image(volume, tf, along_x(from_plus_x), settings);
      EXPECT_LT(worst_against(post, expected), 1.5e-2) << describe(settings.classification, from_plus_x, step);
    }
  }
}

// The last segment of a ray is partial (the box is 23 voxels long, the step
// 3 or 3.3 voxels): under both integrals with constant attenuation the
// ray's alpha is 1 - e^-k (scale-invariant: the whole domain) or
// 1 - e^(-tau L) (standard, L = 2 world units), which a dropped or
// overlong last segment misses by far more than rounding
// (last_partial_segment_dropped, last_segment_full_length,
// post_length_dropped, standard_partial_uses_2d, standard_slice_off_by_one).
TEST(PartialSegment, AlphaOfTheWholeRayMatchesTheClosedForm) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 24);
  const double k = 0.8;
  const TransferFunction tf({{0.0, {1.0, 1.0, 1.0}}, {1.0, {1.0, 1.0, 1.0}}}, {{0.0, k}, {1.0, k}});
  RenderSettings settings;
  settings.width = settings.height = 10;
  settings.termination_opacity = 1.0;
  for (Integral integral : {Integral::ScaleInvariant, Integral::Standard}) {
    settings.integral = integral;
    const double alpha = 1.0 - std::exp(-k * (integral == Integral::Standard ? 2.0 : 1.0));
    for (Classification c : {Classification::Preintegrated, Classification::Post}) {
      settings.classification = c;
      for (double step : {3.0, 3.3}) {
        settings.step_voxels = step;
        for (bool from_plus_x : {false, true}) {
          const Image img = test::render_image(volume, tf, along_x(from_plus_x), settings);
          EXPECT_LT(worst_against(img, glm::dvec4(alpha, alpha, alpha, alpha)), 2e-4)
              << to_string(integral) << ", " << describe(c, from_plus_x, step);
        }
      }
    }
  }
}

// Isosurfaces in a ray's first and last segments, close to the box's
// faces (a thousandth of the domain from them): each crossed once contributes
// exactly its opacity, so two of them (near the entry and near the exit)
// give 1 - (1 - a1)(1 - a2), whatever the step (post_iso_exit_pass_dropped,
// iso_crossing_counted_at_both_ends).
TEST(ExitSegment, IsosurfacesInTheFirstAndLastSegmentsCountOnce) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Ramp}, 24);
  RenderSettings settings;
  settings.width = settings.height = 10;
  settings.termination_opacity = 1.0;
  for (double near_face : {0.001, 0.004, 0.02}) {
    const double lo = near_face, hi = 1.0 - near_face;
    const TransferFunction tf = TransferFunction::isosurfaces_only(
        {{lo, 0.3, {1.0, 0.0, 0.0}}, {hi, 0.6, {0.0, 0.0, 1.0}}});
    for (Classification c : {Classification::Preintegrated, Classification::Post}) {
      settings.classification = c;
      for (double step : {0.5, 2.7, 6.0}) {
        settings.step_voxels = step;
        for (bool from_plus_x : {false, true}) {
          const double a_front = from_plus_x ? 0.6 : 0.3, a_back = from_plus_x ? 0.3 : 0.6;
          const glm::dvec3 front = from_plus_x ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
          const glm::dvec3 back = from_plus_x ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 0, 1);
          const glm::dvec3 rgb = front * a_front + back * a_back * (1.0 - a_front);
          const glm::dvec4 expected(rgb, 1.0 - (1.0 - a_front) * (1.0 - a_back));
          const Image img = test::render_image(volume, tf, along_x(from_plus_x), settings);
          EXPECT_LT(worst_against(img, expected), 2e-6)
              << "isosurfaces " << lo << ", " << hi << "; " << describe(c, from_plus_x, step);
        }
      }
    }
  }
}

// Under the scale-invariant integral only the normalised value t = (s -
// lo) / (hi - lo) matters: a volume stored as a s + b, with its transfer
// function's domain and isosurfaces mapped alike, renders the same image
// in every mode (both classifications, exact and approximate silhouettes,
// Phong and transmissive shading, isosurfaces). Values spanning [-40, 210]
// instead of [0, 1] expose every term that forgets the normalisation, e.g.
// in the silhouette factor |grad t| / |grad t . u|
// (silhouette_without_value_scale, post_silhouette_without_value_scale).
using AffineCase = std::tuple<Classification, Silhouette, Shading>;
class AffineInvariance : public ::testing::TestWithParam<AffineCase> {};

TEST_P(AffineInvariance, MappedValuesAndDomainRenderTheSameImage) {
  const auto [classification, silhouette, shading] = GetParam();
  const Volume base = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 28);
  const double a = 250.0, b = -40.0;
  std::vector<float> mapped(base.voxel_count());
  const glm::ivec3 n = base.dims();
  std::size_t i = 0;
  for (int z = 0; z < n.z; ++z)
    for (int y = 0; y < n.y; ++y)
      for (int x = 0; x < n.x; ++x) mapped[i++] = float(a * base.voxel(x, y, z) + b);
  const Volume scaled_values = Volume::from_floats(n, base.spacing(), base.origin(), mapped);
  std::vector<float> plain(base.voxel_count());
  i = 0;
  for (int z = 0; z < n.z; ++z)
    for (int y = 0; y < n.y; ++y)
      for (int x = 0; x < n.x; ++x) plain[i++] = float(base.voxel(x, y, z));
  const Volume original = Volume::from_floats(n, base.spacing(), base.origin(), plain);
  const std::vector<ColorPoint> colors = {{0.0, {0.1, 0.3, 0.9}}, {1.0, {0.9, 0.4, 0.1}}};
  const std::vector<AttenuationPoint> tau = {{0.0, 0.0}, {0.3, 0.0}, {0.5, 6.0}, {0.7, 0.0}};
  const double lo = 0.0, hi = 1.0;
  const TransferFunction tf(colors, tau, {{0.75, 0.4, {1.0, 1.0, 0.2}}}, std::pair{lo, hi});
  const TransferFunction tf_mapped(colors, tau, {{a * 0.75 + b, 0.4, {1.0, 1.0, 0.2}}},
                                   std::pair{a * lo + b, a * hi + b});
  RenderSettings settings;
  settings.width = settings.height = 32;
  settings.classification = classification;
  settings.silhouette = silhouette;
  settings.shading = shading;
  Camera camera;
  camera.azimuth_deg = 28.0;
  camera.elevation_deg = 21.0;
  const Image one = test::render_image(original, tf, camera, settings);
  const Image two = test::render_image(scaled_values, tf_mapped, camera, settings);
  ASSERT_GT(test::max_alpha(one), 0.1) << "blank test scene";
  // Float rounding of a s + b and of the normalisation: measured 4.8e-4
  // with approximate silhouettes post-classified (min(1, alpha g) near its
  // clamp), below 1e-4 elsewhere. A term that forgets the normalisation
  // changes g 250-fold.
  const test::Difference d = test::compare(one, two, 1e-4);
  EXPECT_LT(d.max_abs, silhouette == Silhouette::Approx ? 1e-3 : 1e-4) << d.describe();
  RecordProperty("max_abs", std::to_string(d.max_abs));
}

INSTANTIATE_TEST_SUITE_P(
    Modes, AffineInvariance,
    ::testing::Combine(::testing::Values(Classification::Preintegrated, Classification::Post),
                       ::testing::Values(Silhouette::Off, Silhouette::Exact, Silhouette::Approx),
                       ::testing::Values(Shading::None, Shading::Phong, Shading::Transmissive)),
    [](const auto& info) {
      std::string s = std::string(to_string(std::get<0>(info.param))) + "_" +
                      to_string(std::get<1>(info.param)) + "_" + to_string(std::get<2>(info.param));
      for (char& ch : s)
        if (ch == '-') ch = '_';
      return s;
    });
