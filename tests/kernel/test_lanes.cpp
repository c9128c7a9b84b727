// Several rays per work-item (kernels/lanes.clh) against one ray per
// work-item: the fast path against the plain one. Both run the same code on
// the same rays, so images agree to float rounding (vector and scalar
// builtins may differ in the last bits), for every part of the marcher: both
// classifications and integrals, isosurfaces, shading, silhouettes,
// empty-space skipping and image sizes that are not multiples of a tile.
// Without skipping the sample counts agree exactly. With it the lanes of a
// work-item look up macro-cells together, when most of them are due
// (raymarch.cl, skip_and_restart), so some lanes look late and take a few
// more samples than one ray per work-item; never fewer.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <string>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

namespace {

struct LaneCase {
  std::string name;
  Integral integral;
  Classification classification;
  Shading shading = Shading::None;
  Silhouette silhouette = Silhouette::Off;
  bool isosurfaces = false;
  FieldEvaluation eval = FieldEvaluation::Grid;
};

std::ostream& operator<<(std::ostream& os, const LaneCase& c) { return os << c.name; }

class LanesMatchOneRayPerItem : public ::testing::TestWithParam<LaneCase> {};

TEST_P(LanesMatchOneRayPerItem, SameImageAndSampleCount) {
  const LaneCase& c = GetParam();
  // Marschner-Lobb with a narrow shell: empty space around it (skipped),
  // isosurfaces crossed in both directions, rays that terminate early.
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 48);
  std::vector<Isosurface> isos;
  if (c.isosurfaces) isos = {{0.3, 0.4, {1, 0, 0}}, {0.7, 0.6, {0, 0, 1}}};
  const TransferFunction tf({{0.0, {0.2, 0.4, 0.9}}, {1.0, {1.0, 0.6, 0.2}}},
                            {{0.0, 0.0}, {0.45, 0.0}, {0.5, 12.0}, {0.55, 0.0}, {1.0, 0.0}}, isos);
  Camera camera;
  camera.azimuth_deg = 35.0;
  camera.elevation_deg = -20.0;
  RenderSettings settings;
  settings.width = 37;  // not a multiple of any tile width
  settings.height = 23;
  settings.integral = c.integral;
  settings.classification = c.classification;
  settings.shading = c.shading;
  settings.silhouette = c.silhouette;
  settings.field_evaluation = c.eval;
  settings.termination_opacity = 0.9;

  Renderer renderer = test::make_renderer(volume, tf);
  for (bool skipping : {false, true}) {
    RenderTuning tuning;
    tuning.empty_space_skipping = skipping;
    tuning.rays_per_item = 1;
    const Image plain = renderer.render(camera, settings, tuning);
    const auto plain_samples = renderer.last_stats().samples;
    ASSERT_GT(test::max_alpha(plain), 0.05) << "test scene is blank";
    for (int lanes : {16, 8, 4}) {
      tuning.rays_per_item = lanes;
      const Image fast = renderer.render(camera, settings, tuning);
      const auto samples = renderer.last_stats().samples;
      const std::string what =
          std::to_string(lanes) + " lanes, skipping " + (skipping ? "on" : "off");
      EXPECT_TRUE(test::matches(fast, plain, {1e-5, 1e-5})) << what;
      if (skipping) {
        EXPECT_GE(samples, plain_samples) << what;
        EXPECT_LE(double(samples), 1.25 * double(plain_samples)) << what;
      } else {
        EXPECT_EQ(samples, plain_samples) << what;
      }
      if (c.name != "pre_si") break;  // every width once; the rest at 16 only
    }
  }
}

constexpr auto SI = Integral::ScaleInvariant;
constexpr auto STD = Integral::Standard;
constexpr auto POST = Classification::Post;
constexpr auto PRE = Classification::Preintegrated;

INSTANTIATE_TEST_SUITE_P(
    Variants, LanesMatchOneRayPerItem,
    ::testing::Values(
        LaneCase{"pre_si", SI, PRE}, LaneCase{"post_si", SI, POST}, LaneCase{"pre_std", STD, PRE},
        LaneCase{"post_std", STD, POST},
        LaneCase{"pre_si_isos_transmissive_exact", SI, PRE, Shading::Transmissive,
                 Silhouette::Exact, true},
        LaneCase{"post_si_isos_phong_approx", SI, POST, Shading::Phong, Silhouette::Approx, true},
        LaneCase{"pre_std_transmissive_diffuse", STD, PRE, Shading::TransmissiveDiffuse},
        LaneCase{"post_si_analytic", SI, POST, Shading::None, Silhouette::Off, false,
                 FieldEvaluation::Analytic}),
    [](const ::testing::TestParamInfo<LaneCase>& info) { return info.param.name; });

TEST(Lanes, RejectsUnsupportedWidths) {
  RenderTuning tuning;
  tuning.rays_per_item = 3;
  EXPECT_THROW(tuning.validate(), InputError);
  tuning.rays_per_item = 16;
  EXPECT_NO_THROW(tuning.validate());
}

}  // namespace
