// OpenCL ray marching against the double-precision CPU reference (rung 3 of
// the oracle ladder), for every field, storage, integral and projection.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cstring>
#include <tuple>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

namespace {

TransferFunction test_tf(FieldKind kind, Integral integral = Integral::ScaleInvariant) {
  // Narrow-ish features so the comparison is not only of smooth haze.
  std::vector<ColorPoint> colors = {
      {0.0, {0.1, 0.2, 0.9}}, {0.5, {0.9, 0.9, 0.2}}, {1.0, {0.9, 0.1, 0.1}}};
  if (kind == FieldKind::Coulomb || kind == FieldKind::Hydrogen) {
    // Values of interest are near the low end of these fields' ranges.
    // tau_p is per world unit and the hydrogen box is 40 units wide.
    const double k = kind == FieldKind::Hydrogen && integral == Integral::Standard ? 0.05 : 1.0;
    return TransferFunction(colors, {{0.0, 0.0}, {0.05, 6.0 * k}, {0.2, 2.0 * k}, {0.3, 0.0}});
  }
  return TransferFunction(colors, {{0.0, 0.0}, {0.4, 0.0}, {0.5, 8.0}, {0.6, 1.0}, {1.0, 3.0}});
}

}  // namespace

using RaymarchCase = std::tuple<FieldKind, FieldEvaluation, Integral, Classification, Projection>;

// Tolerances, from measurements on PoCL. Post-classification: float
// positions and the 4096-entry 1D table against double and the exact
// piecewise-linear function (max |diff| below 1e-4). Pre-integration: the
// table's interpolation against the reference's quadrature of each segment;
// measured max |diff| about 1e-3 (scale-invariant, n = 1024) and 3.5e-3
// (standard, n = 256, on the hydrogen field whose steps are half a world
// unit long).
// The share above max_abs / 2 is not bounded here.
test::ImageTolerance tolerance(Classification c) {
  return c == Classification::Post ? test::ImageTolerance{5e-4 / 2, 5e-4, 5e-6}
                                   : test::ImageTolerance{5e-3 / 2, 5e-3, 1.5e-4};
}

class RaymarchVsReference : public ::testing::TestWithParam<RaymarchCase> {};

TEST_P(RaymarchVsReference, AgreesWithinTolerance) {
  const auto [kind, eval, integral, classification, projection] = GetParam();
  const Volume volume = Volume::from_field(ProceduralField{kind}, 40);
  const TransferFunction tf = test_tf(kind, integral);
  Camera camera;
  camera.projection = projection;
  camera.azimuth_deg = 25.0;
  camera.elevation_deg = 15.0;
  RenderSettings settings;
  settings.width = settings.height = 40;
  settings.field_evaluation = eval;
  settings.integral = integral;
  settings.classification = classification;
  // The scale-invariant table is cheap at any n; the standard 3D table
  // costs n^2 depth sub-step integrations, so it stays at the default.
  settings.table_size = integral == Integral::ScaleInvariant ? 1024 : 256;
  settings.termination_opacity = 1.0;

  const test::RenderedAndReference r = test::render_and_reference(volume, tf, camera, settings);

  ASSERT_GT(test::max_alpha(r.reference), 0.05) << "test scene is blank";
  test::ImageTolerance tol = tolerance(classification);
  tol.fail_fraction = 0.01;
  const test::Difference d = test::compare(r.image, r.reference, tol.threshold);
  EXPECT_TRUE(test::within(d, tol));
  EXPECT_GT(r.stats.samples, 0u);
  RecordProperty("difference", d.describe());
}

INSTANTIATE_TEST_SUITE_P(
    Fields, RaymarchVsReference,
    ::testing::Combine(::testing::Values(FieldKind::Coulomb, FieldKind::MarschnerLobb,
                                         FieldKind::Hydrogen, FieldKind::Sphere),
                       ::testing::Values(FieldEvaluation::Grid, FieldEvaluation::Analytic),
                       ::testing::Values(Integral::ScaleInvariant, Integral::Standard),
                       ::testing::Values(Classification::Post, Classification::Preintegrated),
                       ::testing::Values(Projection::Perspective)));

INSTANTIATE_TEST_SUITE_P(
    Orthographic, RaymarchVsReference,
    ::testing::Combine(::testing::Values(FieldKind::MarschnerLobb),
                       ::testing::Values(FieldEvaluation::Grid),
                       ::testing::Values(Integral::ScaleInvariant, Integral::Standard),
                       ::testing::Values(Classification::Post, Classification::Preintegrated),
                       ::testing::Values(Projection::Orthographic)));

TEST(RaymarchVoxelTypes, IntegerVolumesMatchTheReference) {
  // A uint16, int16 and uint8 version of the same data.
  const glm::ivec3 dims(24, 20, 18);
  const ProceduralField field{FieldKind::MarschnerLobb};
  for (VoxelType type : {VoxelType::UInt8, VoxelType::Int16, VoxelType::UInt16}) {
    std::vector<std::byte> bytes(std::size_t(dims.x) * dims.y * dims.z * voxel_size(type));
    std::size_t n = 0;
    for (int k = 0; k < dims.z; ++k)
      for (int j = 0; j < dims.y; ++j)
        for (int i = 0; i < dims.x; ++i, ++n) {
          const glm::dvec3 p = -1.0 + 2.0 * glm::dvec3(i, j, k) / glm::dvec3(dims - 1);
          const double s = field.value(p);
          if (type == VoxelType::UInt8) {
            bytes[n] = std::byte(std::uint8_t(s * 255.0));
          } else {
            const std::int32_t q = type == VoxelType::Int16 ? std::int32_t(s * 20000.0 - 10000.0)
                                                            : std::int32_t(s * 60000.0);
            const std::uint16_t u = std::uint16_t(q);
            std::memcpy(&bytes[n * 2], &u, 2);
          }
        }
    const Volume volume(dims, {0.5, 0.6, 0.7}, {3, -2, 1}, type, bytes);
    const TransferFunction tf = test_tf(FieldKind::MarschnerLobb);
    Camera camera;
    camera.azimuth_deg = -40.0;
    RenderSettings settings;
    settings.width = settings.height = 32;
    settings.termination_opacity = 1.0;
    settings.table_size = 1024;
    Renderer renderer = test::make_renderer(volume, tf);
    for (Classification c : {Classification::Post, Classification::Preintegrated}) {
      settings.classification = c;
      const Image gpu = renderer.render(camera, settings);
      const Image ref = render_reference(volume, tf, camera, settings);
      ASSERT_GT(test::max_alpha(ref), 0.05);
      EXPECT_TRUE(test::matches(gpu, ref, tolerance(c))) << to_string(type);
    }
  }
}

TEST(RaymarchTermination, StopsEarlyAndStaysWithinTheThreshold) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::Sphere}, 32);
  const TransferFunction tf = TransferFunction::constant({1, 1, 1}, 40.0);
  Camera camera;
  RenderSettings settings;
  settings.width = settings.height = 24;
  Renderer renderer = test::make_renderer(volume, tf);
  settings.termination_opacity = 1.0;
  const Image full = renderer.render(camera, settings);
  const auto full_samples = renderer.last_stats().samples;
  settings.termination_opacity = 0.95;
  const Image early = renderer.render(camera, settings);
  EXPECT_LT(renderer.last_stats().samples, full_samples / 2);
  EXPECT_TRUE(test::matches(early, full, {1e-3, 0.05 + 1e-6}));  // at most the remaining 1 - 0.95
}
