#include "image_compare.hpp"

#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

namespace clrender::test {

std::string Difference::describe() const {
  std::ostringstream s;
  s << "max |diff| " << max_abs << " at (" << worst_x << ", " << worst_y << ") channel "
    << worst_channel << ", mean " << mean_abs << ", failing " << 100.0 * fail_fraction << "%";
  return s.str();
}

Difference compare(const Image& a, const Image& b, double threshold) {
  if (a.width != b.width || a.height != b.height) throw std::invalid_argument("image sizes differ");
  Difference d;
  std::size_t failing = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i) {
    const double diff = std::abs(double(a.rgba[i]) - double(b.rgba[i]));
    const bool nan = std::isnan(a.rgba[i]) != std::isnan(b.rgba[i]);
    if (diff > d.max_abs || nan) {
      d.max_abs = nan ? INFINITY : diff;
      const std::size_t pixel = i / 4;
      d.worst_x = int(pixel % a.width);
      d.worst_y = int(pixel / a.width);
      d.worst_channel = int(i % 4);
    }
    sum += diff;
    if (diff > threshold || nan) ++failing;
  }
  d.mean_abs = sum / double(a.rgba.size());
  d.fail_fraction = double(failing) / double(a.rgba.size());
  return d;
}

::testing::AssertionResult within(const Difference& d, const ImageTolerance& tolerance) {
  std::ostringstream broken;
  const auto bound = [&](const std::string& name, double value,
                         const std::optional<double>& limit) {
    if (limit && !(value < *limit)) {
      broken << (broken.tellp() > 0 ? ", " : "") << name << " " << value << " not below " << *limit;
    }
  };
  bound("max |diff|", d.max_abs, tolerance.max_abs);
  bound("mean |diff|", d.mean_abs, tolerance.mean_abs);
  std::ostringstream share;
  share << "share above " << tolerance.threshold;
  bound(share.str(), d.fail_fraction, tolerance.fail_fraction);
  if (broken.tellp() == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << broken.str() << " (" << d.describe() << ")";
}

::testing::AssertionResult matches(const Image& image, const Image& other,
                                   const ImageTolerance& tolerance) {
  return within(compare(image, other, tolerance.threshold), tolerance);
}

double max_alpha(const Image& image) {
  double m = 0.0;
  for (std::size_t i = 3; i < image.rgba.size(); i += 4) m = std::max(m, double(image.rgba[i]));
  return m;
}

}  // namespace clrender::test
