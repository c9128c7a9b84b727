#pragma once
// Image comparison by thresholds, in the manner of OpenImageIO's
// ImageBufAlgo::compare: the largest difference, the mean difference and the
// share of values above a threshold.
#include <clrender/image.hpp>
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

/// Largest alpha of an image (to check a test scene is not blank).
double max_alpha(const Image& image);

}  // namespace clrender::test
