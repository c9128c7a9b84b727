#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/transfer_function.hpp>
#include <cmath>
#include <sstream>

namespace clrender {
namespace {

template <typename Point>
void validate_positions(const std::vector<Point>& points, const std::string& source,
                        const char* field) {
  if (points.empty()) throw InputError(source + ": " + field + " needs at least one point");
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double x = points[i].x;
    std::ostringstream m;
    m << source << ": " << field << "[" << i << "].x = " << x;
    if (!std::isfinite(x) || x < 0.0 || x > 1.0) throw InputError(m.str() + " is outside [0, 1]");
    if (i > 0 && !(x > points[i - 1].x)) {
      throw InputError(m.str() +
                       " is not greater than the previous point's (points must be "
                       "strictly increasing)");
    }
  }
}

void validate_rgb(const glm::dvec3& c, const std::string& where) {
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(c[k]) || c[k] < 0.0 || c[k] > 1.0) {
      std::ostringstream m;
      m << where << " colour channel " << k << " = " << c[k] << " is outside [0, 1]";
      throw InputError(m.str());
    }
  }
}

// Index of the segment [p[i], p[i+1]] holding x, and the fraction within it;
// clamps to the end values outside the points.
template <typename Point, typename Get>
auto piecewise_linear(const std::vector<Point>& p, double x, Get get) {
  if (x <= p.front().x) return get(p.front());
  if (x >= p.back().x) return get(p.back());
  auto it =
      std::upper_bound(p.begin(), p.end(), x, [](double v, const Point& q) { return v < q.x; });
  const Point& b = *it;
  const Point& a = *(it - 1);
  const double t = (x - a.x) / (b.x - a.x);
  return get(a) * (1.0 - t) + get(b) * t;
}

}  // namespace

TransferFunction::TransferFunction(std::vector<ColorPoint> colors,
                                   std::vector<AttenuationPoint> attenuation,
                                   std::vector<Isosurface> isosurfaces,
                                   std::optional<std::pair<double, double>> domain,
                                   const std::string& source)
    : colors_(std::move(colors)),
      attenuation_(std::move(attenuation)),
      isosurfaces_(std::move(isosurfaces)),
      domain_(domain) {
  validate_positions(colors_, source, "colors");
  validate_positions(attenuation_, source, "attenuation");
  for (std::size_t i = 0; i < colors_.size(); ++i) {
    validate_rgb(colors_[i].rgb, source + ": colors[" + std::to_string(i) + "]");
  }
  for (std::size_t i = 0; i < attenuation_.size(); ++i) {
    const double t = attenuation_[i].tau;
    if (!(t >= 0.0 && t <= kMaxAttenuation)) {
      std::ostringstream m;
      m << source << ": attenuation[" << i << "].tau = " << t << " must be in [0, "
        << kMaxAttenuation << "]";
      throw InputError(m.str());
    }
  }
  for (std::size_t i = 0; i < isosurfaces_.size(); ++i) {
    const Isosurface& s = isosurfaces_[i];
    const std::string where = source + ": isosurfaces[" + std::to_string(i) + "]";
    if (!std::isfinite(s.value)) throw InputError(where + ".value is not finite");
    if (!std::isfinite(s.opacity) || s.opacity < 0.0 || s.opacity > 1.0) {
      std::ostringstream m;
      m << where << ".opacity = " << s.opacity << " is outside [0, 1]";
      throw InputError(m.str());
    }
    validate_rgb(s.rgb, where);
  }
  if (domain_) {
    if (!std::isfinite(domain_->first) || !std::isfinite(domain_->second) ||
        !std::isfinite(domain_->second - domain_->first) || !(domain_->first < domain_->second)) {
      std::ostringstream m;
      m << source << ": domain [" << domain_->first << ", " << domain_->second
        << "] must be finite with lo < hi";
      throw InputError(m.str());
    }
  }
}

TransferFunction TransferFunction::default_for_volume() {
  // Cool-to-warm colours; attenuation rising over the upper two thirds of the
  // domain so low (background) values stay clear.
  std::vector<ColorPoint> colors = {
      {0.0, {0.23, 0.30, 0.75}}, {0.5, {0.87, 0.87, 0.87}}, {1.0, {0.71, 0.02, 0.15}}};
  std::vector<AttenuationPoint> tau = {{0.0, 0.0}, {0.3, 0.0}, {1.0, 8.0}};
  return TransferFunction(colors, tau, {}, std::nullopt, "default transfer function");
}

TransferFunction TransferFunction::constant(glm::dvec3 rgb, double tau) {
  return TransferFunction({{0.0, rgb}}, {{0.0, tau}}, {}, std::nullopt,
                          "constant transfer function");
}

TransferFunction TransferFunction::isosurfaces_only(std::vector<Isosurface> isos) {
  return TransferFunction({{0.0, {1.0, 1.0, 1.0}}}, {{0.0, 0.0}}, std::move(isos), std::nullopt,
                          "isosurfaces");
}

glm::dvec3 TransferFunction::color(double x) const {
  return piecewise_linear(colors_, x, [](const ColorPoint& p) { return p.rgb; });
}

double TransferFunction::attenuation(double x) const {
  return piecewise_linear(attenuation_, x, [](const AttenuationPoint& p) { return p.tau; });
}

std::pair<double, double> TransferFunction::domain_or(double vmin, double vmax) const {
  if (domain_) return *domain_;
  if (!(vmax > vmin)) return {vmin - 0.5, vmin + 0.5};
  return {vmin, vmax};
}

TransferFunction TransferFunction::with_isosurfaces(std::vector<Isosurface> isos) const {
  return TransferFunction(colors_, attenuation_, std::move(isos), domain_, "transfer function");
}

TransferFunction TransferFunction::with_isosurface_peaks(double width, double lo, double hi) const {
  struct Peak {
    double x, height;
    glm::dvec3 rgb;
  };
  std::vector<Peak> peaks;
  const double half = 0.5 * width;
  for (const Isosurface& iso : isosurfaces_) {
    if (iso.opacity <= 0.0) continue;
    const double x = (iso.value - lo) / (hi - lo);
    const double area = -std::log(1.0 - std::min(iso.opacity, 0.999));
    peaks.push_back({x, 2.0 * area / width, iso.rgb});
  }
  auto tents = [&](double x) {
    double t = 0.0;
    for (const Peak& p : peaks) t += p.height * std::max(0.0, 1.0 - std::abs(x - p.x) / half);
    return t;
  };
  // Sum of piecewise-linear functions: evaluate at the union of breakpoints,
  // clipped to [0, 1].
  std::vector<double> xs;
  for (const auto& p : attenuation_) xs.push_back(p.x);
  for (const Peak& p : peaks) {
    for (double x : {p.x - half, p.x, p.x + half}) xs.push_back(std::clamp(x, 0.0, 1.0));
  }
  xs.push_back(0.0);
  xs.push_back(1.0);
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<AttenuationPoint> tau;
  for (double x : xs) tau.push_back({x, attenuation(x) + tents(x)});

  // Colours: the isosurface's inside its tent, the original elsewhere.
  auto inside = [&](double x) {
    for (const Peak& p : peaks) {
      if (std::abs(x - p.x) <= half) return true;
    }
    return false;
  };
  std::vector<ColorPoint> colors;
  for (const auto& c : colors_) {
    if (!inside(c.x)) colors.push_back(c);
  }
  for (const Peak& p : peaks) {
    for (double x : {p.x - half, p.x, p.x + half}) {
      if (x >= 0.0 && x <= 1.0) colors.push_back({x, p.rgb});
    }
  }
  std::sort(colors.begin(), colors.end(),
            [](const ColorPoint& a, const ColorPoint& b) { return a.x < b.x; });
  colors.erase(std::unique(colors.begin(), colors.end(),
                           [](const ColorPoint& a, const ColorPoint& b) { return a.x == b.x; }),
               colors.end());
  if (colors.empty()) colors.push_back({0.0, {1.0, 1.0, 1.0}});
  return TransferFunction(colors, tau, {}, domain_, "isosurface peaks");
}

}  // namespace clrender
