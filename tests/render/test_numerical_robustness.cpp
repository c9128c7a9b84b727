// Numerical corner cases through the OpenCL renderer, against the CPU
// reference and closed forms: rays that graze the box or run along its
// faces and edges, a camera inside the volume, constant regions
// (s_f = s_b), optical depths in the thousands and beyond, and isosurfaces
// exactly at sample values. No output pixel may be NaN or infinite.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>
#include <functional>
#include <string>
#include <tuple>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

namespace {

constexpr int kN = 9;  // voxels per axis; the box is [0, 8]^3 (spacing 1, origin 0)

Volume volume_of(const std::function<double(int, int, int)>& f) {
  std::vector<float> values;
  for (int k = 0; k < kN; ++k)
    for (int j = 0; j < kN; ++j)
      for (int i = 0; i < kN; ++i) values.push_back(float(f(i, j, k)));
  return Volume::from_floats(glm::ivec3(kN), glm::dvec3(1.0), glm::dvec3(0.0), values);
}

// A smooth field with gradients in every direction, values in [0, 1].
Volume smooth_volume() {
  return volume_of([](int i, int j, int k) {
    const double x = i - 3.0, y = j - 4.5, z = k - 5.0;
    return (x * x + y * y + z * z) / 80.0;
  });
}

// No isosurface: where a ray touches one tangentially, float and double
// rounding may disagree on whether it crosses at all (isosurfaces at sample
// values have their own test below).
TransferFunction haze(double tau = 3.0) {
  return TransferFunction({{0.0, {0.1, 0.3, 1.0}}, {0.5, {1.0, 1.0, 0.2}}, {1.0, {1.0, 0.2, 0.1}}},
                          {{0.0, 0.2 * tau}, {0.3, tau}, {0.6, 0.1 * tau}, {1.0, 0.5 * tau}});
}

void expect_finite(const Image& img, const std::string& what) {
  int bad = 0;
  for (std::size_t i = 0; i < img.rgba.size(); ++i) {
    if (!std::isfinite(img.rgba[i]) && bad++ < 3) {
      ADD_FAILURE() << what << ": value " << i << " (pixel " << i / 4 << ") is " << img.rgba[i];
    }
  }
  EXPECT_EQ(bad, 0) << what << ": non-finite values";
}

RenderSettings small(Integral integral, Classification classification, int size = 33) {
  RenderSettings s;
  s.width = s.height = size;  // odd: the middle row and column have u = v = 0 exactly
  s.integral = integral;
  s.classification = classification;
  s.step_voxels = 0.5;
  return s;
}

double tolerance(Classification c) { return c == Classification::Post ? 5e-4 : 5e-3; }

using Case = std::tuple<Integral, Classification>;
std::string case_name(const testing::TestParamInfo<Case>& info) {
  return std::string(std::get<0>(info.param) == Integral::ScaleInvariant ? "ScaleInvariant"
                                                                         : "Standard") +
         (std::get<1>(info.param) == Classification::Post ? "Post" : "Preintegrated");
}

// Renders with the kernel and the reference; both finite, within tolerance.
Image expect_matches_reference(const Volume& v, const TransferFunction& tf, const Camera& camera,
                               const RenderSettings& s, const std::string& what) {
  const Image gpu = test::render_image(v, tf, camera, s);
  const Image ref = render_reference(v, tf, camera, s);
  expect_finite(gpu, what + " (kernel)");
  expect_finite(ref, what + " (reference)");
  const test::Difference d = test::compare(gpu, ref, tolerance(s.classification));
  EXPECT_LE(d.max_abs, tolerance(s.classification)) << what << ": " << d.describe();
  return gpu;
}

class Robustness : public testing::TestWithParam<Case> {};

}  // namespace

TEST_P(Robustness, RaysAlongFacesAndEdgesOfTheBoxMatchTheReference) {
  const auto [integral, classification] = GetParam();
  const Volume v = smooth_volume();
  const RenderSettings s = small(integral, classification);
  // Orthographic, straight down -z: every ray is parallel to two axes. The
  // middle column runs exactly in the face x = 0, the middle row of the
  // second view exactly along the edge x = 0, y = 0; half of each image
  // misses the box.
  for (const glm::dvec3 at :
       {glm::dvec3(0.0, 4.0, 4.0), glm::dvec3(0.0, 0.0, 4.0), glm::dvec3(8.0, 8.0, 4.0)}) {
    Camera c;
    c.projection = Projection::Orthographic;
    c.explicit_eye = true;
    c.eye = at + glm::dvec3(0.0, 0.0, 30.0);
    c.look_at = at;
    const std::string what = "view at (" + std::to_string(at.x) + ", " + std::to_string(at.y) + ")";
    const Image img = expect_matches_reference(v, haze(), c, s, what);
    // The ray in the face (or along the edge) sees the volume; beside it,
    // outside the box, nothing.
    EXPECT_GT(img.at(s.width / 2, s.height / 2).a, 0.05) << what;
    EXPECT_EQ(img.at(at.x == 0.0 ? 0 : s.width - 1, s.height / 2).a, 0.0f) << what;
  }
  // Grazing perspective rays: the box's silhouette edges from a corner view.
  Camera corner;
  corner.azimuth_deg = 45.0;
  corner.elevation_deg = 35.264389682754654;  // atan(1 / sqrt 2): along the diagonal
  expect_matches_reference(v, haze(), corner, s, "corner view");
}

TEST_P(Robustness, CameraInsideTheVolumeMatchesTheReference) {
  const auto [integral, classification] = GetParam();
  const Volume v = smooth_volume();
  const RenderSettings s = small(integral, classification);
  for (const glm::dvec3 eye :
       {glm::dvec3(4.0, 4.0, 4.0), glm::dvec3(0.0, 4.0, 4.0), glm::dvec3(1.5, 2.5, 7.25)}) {
    Camera c;
    c.explicit_eye = true;
    c.eye = eye;
    c.look_at = glm::dvec3(8.0, 5.0, 3.0);
    c.fov_deg = 100.0;
    const Image img = expect_matches_reference(v, haze(), c, s, "eye inside");
    EXPECT_GT(test::max_alpha(img), 0.05);
  }
}

TEST_P(Robustness, ConstantRegionsAreTransparentUnderTheScaleInvariantIntegral) {
  const auto [integral, classification] = GetParam();
  // s_f = s_b everywhere in the left half (x <= 4), a ramp on the right.
  const Volume v = volume_of([](int i, int, int) { return i <= 4 ? 0.25 : 0.25 + (i - 4) * 0.15; });
  const TransferFunction tf({{0.0, {1.0, 0.5, 0.2}}}, {{0.0, 0.2}, {1.0, 0.2}});
  RenderSettings s = small(integral, classification);
  Camera c;  // looks down -z: the left half of the image sees only the constant region
  c.projection = Projection::Orthographic;
  c.explicit_eye = true;
  c.eye = {4.0, 4.0, 30.0};
  c.look_at = {4.0, 4.0, 4.0};
  c.zoom = 1.7;  // the box fills the view
  const Image img = expect_matches_reference(v, tf, c, s, "half constant");
  const RayFrame f = make_ray_frame(c, v.box_min(), v.box_max(), 1.0);
  int checked = 0;
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      glm::dvec3 o, u;
      f.ray(x, y, s.width, s.height, o, u);
      if (o.x < 0.0 || o.x > 3.5 || o.y < 0.0 || o.y > 8.0) continue;
      ++checked;
      if (integral == Integral::ScaleInvariant) {
        // No variation along the ray: exactly transparent, whatever tau is.
        EXPECT_EQ(img.at(x, y).a, 0.0f) << x << "," << y;
      } else {
        // Physical length 8 at tau 0.2 per unit: 1 - e^-1.6.
        EXPECT_NEAR(img.at(x, y).a, 1.0 - std::exp(-1.6), 1e-4) << x << "," << y;
      }
    }
  }
  EXPECT_GT(checked, 50);
}

TEST_P(Robustness, OpticalDepthsInTheThousandsAndBeyondStayFinite) {
  const auto [integral, classification] = GetParam();
  const Volume v = smooth_volume();
  Camera c;
  c.azimuth_deg = 30.0;
  c.elevation_deg = 20.0;
  const RenderSettings s = small(integral, classification, 25);
  // Total depths in the thousands: opaque wherever the rays cross the field.
  const Image img = test::render_image(v, haze(3000.0), c, s);
  const Image ref = render_reference(v, haze(3000.0), c, s);
  expect_finite(img, "tau 3000");
  const test::Difference d = test::compare(img, ref, tolerance(classification));
  if (integral == Integral::ScaleInvariant && classification == Classification::Preintegrated) {
    // One cell of the n = 256 table spans an optical depth of up to 12 here,
    // and interpolating within it misses the reference by up to 0.6 in
    // alpha at a few pixels (0.11 at n = 2048; measured): the table's
    // resolution, not a fault. On average the images agree, and each pixel
    // is bounded: by 0.65 at n = 256, by 0.15 at n = 2048 (0.11 measured),
    // with all but a few pixels much closer.
    EXPECT_LE(d.mean_abs, 0.01) << d.describe();
    EXPECT_LE(d.max_abs, 0.65) << d.describe();
    EXPECT_LE(d.fail_fraction, 0.04) << d.describe();  // 2.7 % measured
    RenderSettings fine = s;
    fine.table_size = 2048;
    const test::Difference df = test::compare(test::render_image(v, haze(3000.0), c, fine),
                                              render_reference(v, haze(3000.0), c, fine), 0.02);
    EXPECT_LE(df.max_abs, 0.15) << df.describe();
    EXPECT_LE(df.fail_fraction, 0.01) << df.describe();  // 0.36 % measured
    RecordProperty("n256", d.describe());
    RecordProperty("n2048", df.describe());
  } else {
    EXPECT_LE(d.max_abs, tolerance(classification)) << d.describe();
  }
  EXPECT_GT(test::max_alpha(img), 0.999);
  // Premultiplied values stay within [0, 1] up to the tables' interpolation.
  const float most = 1.0f + float(tolerance(classification));
  for (float x : img.rgba) EXPECT_LE(x, most);
  // Up to the largest attenuation allowed: no reference, but no NaN either.
  for (double tau : {1e8, kMaxAttenuation}) {
    const Image extreme = test::render_image(v, haze(tau), c, s);
    expect_finite(extreme, "tau " + std::to_string(tau));
    for (float x : extreme.rgba) EXPECT_LE(x, most) << "tau " << tau;
    EXPECT_GT(test::max_alpha(extreme), 0.999) << "tau " << tau;
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllIntegrals, Robustness,
    testing::Combine(testing::Values(Integral::ScaleInvariant, Integral::Standard),
                     testing::Values(Classification::Post, Classification::Preintegrated)),
    case_name);

using IsoCase = std::tuple<Classification, double /*step*/>;
class IsosurfaceAtASample : public testing::TestWithParam<IsoCase> {};

TEST_P(IsosurfaceAtASample, CountsOnceAlsoOnAPlateauAtTheIsovalue) {
  const auto [classification, step] = GetParam();
  // Values k/8 along x, exactly representable; the isovalue 0.5 is the value
  // of voxel 4, and the second volume holds it over voxels 3..5. Rays along
  // +x enter at x = 0, so with these steps samples fall on voxel 4 exactly.
  const Volume ramp = volume_of([](int i, int, int) { return i / 8.0; });
  const Volume plateau = volume_of([](int i, int, int) {
    return i < 3 ? i / 6.0 : i <= 5 ? 0.5 : (i - 2) / 6.0;
  });
  const TransferFunction tf = TransferFunction::isosurfaces_only({{0.5, 0.4, {1.0, 0.5, 0.2}}});
  RenderSettings s = small(Integral::ScaleInvariant, classification, 17);
  s.step_voxels = step;
  Camera c;
  c.projection = Projection::Orthographic;
  c.explicit_eye = true;
  c.eye = {-20.0, 4.0, 4.0};
  c.look_at = {4.0, 4.0, 4.0};
  c.zoom = 1.6;
  for (const Volume* v : {&ramp, &plateau}) {
    const std::string what = v == &ramp ? "ramp" : "plateau";
    const Image img = test::render_image(*v, tf, c, s);
    expect_finite(img, what);
    const Image ref = render_reference(*v, tf, c, s);
    const RayFrame f = make_ray_frame(c, v->box_min(), v->box_max(), 1.0);
    int inside = 0;
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        glm::dvec3 o, u;
        f.ray(x, y, s.width, s.height, o, u);
        if (o.y < 0.0 || o.y > 8.0 || o.z < 0.0 || o.z > 8.0) continue;
        ++inside;
        EXPECT_NEAR(img.at(x, y).a, 0.4, 1e-5) << what << " pixel " << x << "," << y;
        EXPECT_NEAR(ref.at(x, y).a, 0.4, 1e-7) << what << " reference pixel " << x << "," << y;
      }
    }
    EXPECT_GT(inside, 50) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(Steps, IsosurfaceAtASample,
                         testing::Combine(testing::Values(Classification::Post,
                                                          Classification::Preintegrated),
                                          testing::Values(1.0, 0.5, 0.25)));
