// The paper's claims (issue 5), asserted on the measurements that
// clrender_claims prints for the gallery (tools/claims/claims.hpp; the
// method, counting crossings on the closed-form field, is explained there).
// Small images keep them fast; the bounds leave room for other sizes.
#include <gtest/gtest.h>

#include <claims.hpp>
#include <cmath>
#include <cstdio>

#include "device_fixture.hpp"

using namespace clrender;
using namespace clrender::claims;

namespace {

constexpr int kSize = 128;

// Every clean ray of a scale-invariant isosurface-only image has opacity
// exactly alpha0 per crossing (up to float rounding; the claim asks 1e-3).
void expect_exactly(const Spread& s, double alpha0, const char* what) {
  EXPECT_NEAR(s.min, alpha0, 1e-4) << what;
  EXPECT_NEAR(s.max, alpha0, 1e-4) << what;
}

}  // namespace

TEST(Claims, HelpersInvertCompositingAndSummarise) {
  // Three crossings of opacity 0.3 composite to 1 - 0.7^3.
  EXPECT_NEAR(per_crossing(1.0 - 0.7 * 0.7 * 0.7, 3), 0.3, 1e-12);
  EXPECT_EQ(per_crossing(1.0, 2), 1.0);
  // A peak of area -ln(1 - a) crossed at slope 1 gives a; at slope 1/2, 1 - (1 - a)^2.
  EXPECT_NEAR(standard_peak_alpha(0.4, 1.0), 0.4, 1e-12);
  EXPECT_NEAR(standard_peak_alpha(0.4, 2.0), 1.0 - 0.36, 1e-12);
  const Spread s = spread_of({1.0, 2.0, 3.0, 6.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 6.0);
  EXPECT_NEAR(s.std, std::sqrt(3.5), 1e-12);
  EXPECT_NEAR(correlation({1, 2, 3}, {2, 4, 6}), 1.0, 1e-12);
  EXPECT_NEAR(correlation({1, 2, 3}, {3, 2, 1}), -1.0, 1e-12);
}

TEST(Claims, Figure1CopiesGetTheSameOpacityOnlyUnderTheScaleInvariantIntegral) {
  const CopiesClaim c = measure_coulomb_copies(test::shared_device(), kSize);
  ASSERT_EQ(c.per_crossing.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    ASSERT_GT(c.per_crossing[k].scale_invariant.count, 1000u) << "copy " << k;
    expect_exactly(c.per_crossing[k].scale_invariant, c.iso_opacity, "scale-invariant");
    std::printf(
        "copy scaled %.2f: per-crossing opacity standard %.4f [%.4f..%.4f], "
        "scale-invariant %.6f\n",
        c.scale[k], c.per_crossing[k].standard.mean, c.per_crossing[k].standard.min,
        c.per_crossing[k].standard.max, c.per_crossing[k].scale_invariant.mean);
  }
  // Corresponding pixels of the three views agree...
  ASSERT_GT(c.corresponding_pixels, 1000u);
  EXPECT_LT(c.corresponding_max_diff_scale_invariant, 1e-3);
  // ...and under the standard integral the smaller a copy, the larger its
  // gradient and the fainter it is.
  EXPECT_GT(c.corresponding_max_diff_standard, 0.1);
  EXPECT_GT(c.per_crossing[0].standard.mean, c.per_crossing[1].standard.mean + 0.05);
  EXPECT_GT(c.per_crossing[1].standard.mean, c.per_crossing[2].standard.mean + 0.05);
  EXPECT_GT(c.per_crossing[0].standard.mean / c.per_crossing[2].standard.mean, 1.3);
  std::printf("corresponding pixels: max |dA| standard %.4f, scale-invariant %.2e\n",
              c.corresponding_max_diff_standard, c.corresponding_max_diff_scale_invariant);
}

TEST(Claims, Figure8MarschnerLobbStandardOpacityVariesWithTheGradient) {
  const GradientClaim g = measure_marschner_lobb(test::shared_device(), kSize);
  ASSERT_GT(g.per_crossing.scale_invariant.count, 2000u);
  expect_exactly(g.per_crossing.scale_invariant, g.iso_opacity, "scale-invariant");
  EXPECT_LT(g.per_crossing.scale_invariant.std, 1e-5);
  const Spread& s = g.per_crossing.standard;
  EXPECT_GT(s.std, 0.08);
  EXPECT_GT(s.max - s.min, 0.5);
  // The variation is the gradient's: the peak's law 1 - exp(ln(1 - a0) / |ds/dxi|)
  // predicts it (not exactly: the field is not linear across the peak at ridges).
  EXPECT_GT(g.standard_gradient_correlation, 0.8);
  // ...and as a law, pixel by pixel: half the pixels within 0.01 of it
  // (measured 0.003), nine in ten within 0.12 (0.072; the rest sit on
  // ridges). A peak of the wrong area moves the median by about 0.1.
  EXPECT_LT(g.law_median_error, 0.01);
  EXPECT_LT(g.law_p90_error, 0.12);
  std::printf("gradient law per pixel: median error %.4f, 90th percentile %.4f\n",
              g.law_median_error, g.law_p90_error);
  std::printf(
      "Marschner-Lobb per-crossing opacity: standard %.4f..%.4f sd %.4f "
      "(correlation with the gradient's law %.3f), scale-invariant %.6f..%.6f\n",
      s.min, s.max, s.std, g.standard_gradient_correlation, g.per_crossing.scale_invariant.min,
      g.per_crossing.scale_invariant.max);
}

// The claims of Figures 1 and 8(b) post-classified too, colour as well as
// alpha: every crossing exactly alpha0, corresponding pixels of the copies
// equal, and each pixel's premultiplied colour alpha times the
// isosurface's (pre-integrated as well).
TEST(Claims, Figures1And8HoldPostClassifiedInColourToo) {
  for (Classification c : {Classification::Post, Classification::Preintegrated}) {
    SCOPED_TRACE(to_string(c));
    const CopiesClaim copies = measure_coulomb_copies(test::shared_device(), kSize, c);
    ASSERT_EQ(copies.per_crossing.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      ASSERT_GT(copies.per_crossing[k].scale_invariant.count, 1000u) << "copy " << k;
      expect_exactly(copies.per_crossing[k].scale_invariant, copies.iso_opacity, "copies");
    }
    EXPECT_LT(copies.corresponding_max_diff_scale_invariant, 1e-3);
    EXPECT_GT(copies.corresponding_max_diff_standard, 0.1);
    EXPECT_LT(copies.colour_error_scale_invariant, 1e-5);
    const GradientClaim ml = measure_marschner_lobb(test::shared_device(), kSize, c);
    ASSERT_GT(ml.per_crossing.scale_invariant.count, 2000u);
    expect_exactly(ml.per_crossing.scale_invariant, ml.iso_opacity, "Marschner-Lobb");
    EXPECT_GT(ml.per_crossing.standard.std, 0.08);
    EXPECT_LT(ml.colour_error_scale_invariant, 1e-5);
  }
}

TEST(Claims, Figure8HydrogenRingIsMoreOpaqueOnlyUnderTheStandardIntegral) {
  const RingClaim h = measure_hydrogen_ring(test::shared_device(), kSize);
  ASSERT_GT(h.ring.scale_invariant.count, 200u);
  ASSERT_GT(h.lobes.scale_invariant.count, 200u);
  expect_exactly(h.ring.scale_invariant, h.iso_opacity, "ring");
  expect_exactly(h.lobes.scale_invariant, h.iso_opacity, "lobes");
  EXPECT_GT(h.ring.standard.mean / h.lobes.standard.mean, 1.2);
  std::printf(
      "hydrogen per-crossing opacity, ring / lobes: standard %.4f / %.4f, "
      "scale-invariant %.6f / %.6f\n",
      h.ring.standard.mean, h.lobes.standard.mean, h.ring.scale_invariant.mean,
      h.lobes.scale_invariant.mean);
}

TEST(Claims, Figure3IsosurfaceStackConvergesToTheConstantTransferFunctionLikeOneOverN) {
  const std::vector<StackError> e =
      measure_isosurface_stack(test::shared_device(), kSize, {3, 6, 12, 24, 48});
  for (std::size_t i = 1; i < e.size(); ++i) {
    const double ratio = e[i - 1].mean_abs / e[i].mean_abs;
    EXPECT_GT(ratio, 1.5) << e[i].isosurfaces << " isosurfaces";
    EXPECT_LT(ratio, 2.6) << e[i].isosurfaces << " isosurfaces";
    EXPECT_LT(e[i].max_abs, e[i - 1].max_abs);
  }
  EXPECT_LT(e.back().mean_abs, 5e-3);
  std::printf("isosurface stack vs constant tau, mean |dA|:");
  for (const StackError& s : e) std::printf(" N=%d %.2e", s.isosurfaces, s.mean_abs);
  std::printf("\n");
}

TEST(Claims, Figure6BacklightAddsNothingToPhongButShinesThroughTransmissive) {
  // Exactly behind: Phong cannot reflect it anywhere (see claims.hpp).
  const BacklightClaim behind =
      measure_backlight(test::shared_device(), kSize, glm::dvec3(0.0, 0.0, -1.0));
  ASSERT_GT(behind.pixels, 1000u);
  EXPECT_LT(behind.phong_gain.mean, 1e-4);
  EXPECT_LT(behind.phong_gain.max, 0.03);  // perspective: the view direction varies over the image
  EXPECT_GT(behind.transmissive_gain.mean, 0.1);
  EXPECT_GE(behind.phong_gain.min, -1e-6);  // light never darkens
  // The gallery's light, off axis: a little reflection, much transmission.
  const BacklightClaim gallery =
      measure_backlight(test::shared_device(), kSize, glm::dvec3(0.2, 0.3, -1.0));
  EXPECT_LT(gallery.phong_gain.mean, 0.01);
  EXPECT_GT(gallery.transmissive_gain.mean, 10.0 * gallery.phong_gain.mean);
  std::printf(
      "backlight, luminance over ambient %.4f: behind phong %.2e transmissive %.4f; "
      "gallery light phong %.4f transmissive %.4f\n",
      behind.ambient_mean, behind.phong_gain.mean, behind.transmissive_gain.mean,
      gallery.phong_gain.mean, gallery.transmissive_gain.mean);
}
