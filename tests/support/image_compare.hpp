#pragma once
// Image comparison by thresholds, in the manner of OpenImageIO's
// ImageBufAlgo::compare: the largest difference, the mean difference and the
// share of values above a threshold.
#include <gtest/gtest.h>

#include <clrender/image.hpp>
#include <optional>
#include <string>

namespace clrender::test {

struct Difference {
  double max_abs = 0.0;
  double mean_abs = 0.0;
  double fail_fraction = 0.0;  ///< share of channel values differing by more than the threshold
  int worst_x = -1, worst_y = -1, worst_channel = -1;
  std::string describe() const;
};

Difference compare(const Image& a, const Image& b, double threshold = 1e-3);

/// Bounds on a Difference (of compare(image, other, threshold)): its largest
/// difference below max_abs and, where given, its mean below mean_abs and its
/// share of values above the threshold below fail_fraction (each strictly).
struct ImageTolerance {
  ImageTolerance(double threshold_, double max_abs_, std::optional<double> mean_abs_ = std::nullopt,
                 std::optional<double> fail_fraction_ = std::nullopt)
      : threshold(threshold_),
        max_abs(max_abs_),
        mean_abs(mean_abs_),
        fail_fraction(fail_fraction_) {}
  double threshold;
  double max_abs;
  std::optional<double> mean_abs;
  std::optional<double> fail_fraction;
};

/// Whether `d` keeps within `tolerance`; a failure names each bound broken,
/// with d.describe(). Use as EXPECT_TRUE(test::within(d, tolerance)) << what.
::testing::AssertionResult within(const Difference& d, const ImageTolerance& tolerance);

/// within(compare(image, other, tolerance.threshold), tolerance).
::testing::AssertionResult matches(const Image& image, const Image& other,
                                   const ImageTolerance& tolerance);

/// Largest alpha of an image (to check a test scene is not blank).
double max_alpha(const Image& image);

}  // namespace clrender::test
