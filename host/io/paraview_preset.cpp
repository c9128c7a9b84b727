// ParaView colour-map presets (the JSON ParaView's "Choose Preset" dialog
// imports and exports) as transfer functions; the mapping is documented in
// docs/transfer_function_format.md.
#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <sstream>

#include "io/transfer_function_json.hpp"

namespace clrender::io {
namespace {

using nlohmann::json;

// ParaView's opacity 1 is opaque over one unit; attenuation stays finite.
constexpr double kMaxOpacity = 1.0 - 1e-6;
// Resampling per segment for colour spaces other than RGB and for opacity
// curves (midpoint, sharpness, and the nonlinear -ln(1 - alpha)).
constexpr int kSubsamples = 32;
constexpr double kPi = 3.14159265358979323846;

// ParaView's keys that say nothing about colour or opacity over the range.
const char* const kIgnoredKeys[] = {"Creator",
                                    "Source",
                                    "License",
                                    "DefaultMap",
                                    "NanColor",
                                    "NanOpacity",
                                    "BelowRangeColor",
                                    "AboveRangeColor",
                                    "UseBelowRangeColor",
                                    "UseAboveRangeColor",
                                    "Annotations",
                                    "ShowIndexedColorActiveValues",
                                    "hsvWrap",
                                    "Description"};

enum class ColorSpace { RGB, HSV, Lab, Diverging, Step };

class Preset {
 public:
  Preset(const json& object, const std::string& where) : o_(object), where_(where) {}

  [[noreturn]] void fail(const std::string& what) const { throw InputError(where_ + what); }

  void check_keys() const {
    for (auto it = o_.begin(); it != o_.end(); ++it) {
      const std::string& k = it.key();
      if (k == "Name" || k == "RGBPoints" || k == "Points" || k == "ColorSpace" ||
          k == "Positions" || k == "OpacityUnit" || k == "IndexedColors") {
        continue;
      }
      if (std::none_of(std::begin(kIgnoredKeys), std::end(kIgnoredKeys),
                       [&](const char* a) { return k == a; })) {
        fail("unknown key '" + k +
             "' (ParaView preset keys: Name, RGBPoints, Points, ColorSpace, "
             "plus clrender's Positions, OpacityUnit)");
      }
    }
    if (o_.contains("IndexedColors") && !o_.contains("RGBPoints")) {
      fail("IndexedColors: categorical presets are not supported (need RGBPoints)");
    }
    if (!o_.contains("RGBPoints")) fail("missing 'RGBPoints' (x, r, g, b, ...)");
  }

  // A flat array of `stride`-tuples with strictly increasing x.
  std::vector<double> rows(const char* key, std::size_t stride) const {
    const json& a = o_.at(key);
    const std::string what = std::string(key);
    if (!a.is_array() || a.empty() || a.size() % stride != 0) {
      std::ostringstream m;
      m << what << " must be a non-empty array of " << stride << "-number rows";
      fail(m.str());
    }
    std::vector<double> v;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_number() || !std::isfinite(a[i].get<double>())) {
        fail(what + "[" + std::to_string(i) + "] must be a finite number");
      }
      v.push_back(a[i].get<double>());
    }
    for (std::size_t i = stride; i < v.size(); i += stride) {
      if (!(v[i] > v[i - stride])) {
        std::ostringstream m;
        m << what << "[" << i << "]: x = " << v[i] << " does not increase (previous "
          << v[i - stride] << ")";
        fail(m.str());
      }
    }
    return v;
  }

  ColorSpace color_space() const {
    auto it = o_.find("ColorSpace");
    if (it == o_.end()) return ColorSpace::RGB;  // vtkColorTransferFunction's default
    const std::string s = it->is_string() ? it->get<std::string>() : "";
    if (s == "RGB") return ColorSpace::RGB;
    if (s == "HSV") return ColorSpace::HSV;
    // CIEDE2000 paths are approximated by straight Lab interpolation.
    if (s == "Lab" || s == "CIELAB" || s == "Lab/CIEDE2000") return ColorSpace::Lab;
    if (s == "Diverging") return ColorSpace::Diverging;
    if (s == "Step") return ColorSpace::Step;
    fail("ColorSpace must be one of RGB, HSV, Lab, Lab/CIEDE2000, Diverging, Step");
  }

  bool hsv_wrap() const {
    auto it = o_.find("hsvWrap");
    return it != o_.end() &&
           ((it->is_boolean() && it->get<bool>()) || (it->is_number() && it->get<double>() != 0.0));
  }

  // clrender's addition: the length (standard integral, world units) or the
  // fraction of the domain (scale-invariant) over which a ray gets the
  // preset's opacity. ParaView's own is one world unit.
  double opacity_unit() const {
    auto it = o_.find("OpacityUnit");
    if (it == o_.end()) return 1.0;
    if (!it->is_number() || !(it->get<double>() > 0.0) || !std::isfinite(it->get<double>())) {
      fail("OpacityUnit must be a finite number > 0");
    }
    return it->get<double>();
  }

  bool data_positions() const {
    auto it = o_.find("Positions");
    if (it == o_.end()) return false;
    if (it->is_string() && it->get<std::string>() == "data") return true;
    if (it->is_string() && it->get<std::string>() == "normalized") return false;
    fail("Positions must be \"normalized\" or \"data\"");
  }

 private:
  const json& o_;
  std::string where_;
};

// --- colour spaces, as vtkColorTransferFunction interpolates them ---------

glm::dvec3 rgb_to_hsv(glm::dvec3 c) {
  const double mx = std::max({c.r, c.g, c.b}), mn = std::min({c.r, c.g, c.b});
  const double d = mx - mn;
  double h = 0.0;
  if (d > 0.0) {
    if (mx == c.r) {
      h = (c.g - c.b) / d;
    } else if (mx == c.g) {
      h = 2.0 + (c.b - c.r) / d;
    } else {
      h = 4.0 + (c.r - c.g) / d;
    }
    h /= 6.0;
    if (h < 0.0) h += 1.0;
  }
  return {h, mx > 0.0 ? d / mx : 0.0, mx};
}

glm::dvec3 hsv_to_rgb(glm::dvec3 hsv) {
  const double h = (hsv.x - std::floor(hsv.x)) * 6.0, s = hsv.y, v = hsv.z;
  const int i = std::min(int(h), 5);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  switch (i) {
    case 0:
      return {v, t, p};
    case 1:
      return {q, v, p};
    case 2:
      return {p, v, t};
    case 3:
      return {p, q, v};
    case 4:
      return {t, p, v};
    default:
      return {v, p, q};
  }
}

// sRGB (as VTK's vtkMath::RGBToLab: gamma-decoded, D65 white) to CIELAB.
const glm::dvec3 kWhite(0.9505, 1.0, 1.089);

glm::dvec3 rgb_to_lab(glm::dvec3 c) {
  auto lin = [](double v) { return v > 0.04045 ? std::pow((v + 0.055) / 1.055, 2.4) : v / 12.92; };
  const double r = lin(c.r), g = lin(c.g), b = lin(c.b);
  const glm::dvec3 xyz(0.4124 * r + 0.3576 * g + 0.1805 * b, 0.2126 * r + 0.7152 * g + 0.0722 * b,
                       0.0193 * r + 0.1192 * g + 0.9505 * b);
  auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; };
  const double fx = f(xyz.x / kWhite.x), fy = f(xyz.y / kWhite.y), fz = f(xyz.z / kWhite.z);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

glm::dvec3 lab_to_rgb(glm::dvec3 lab) {
  const double fy = (lab.x + 16.0) / 116.0, fx = fy + lab.y / 500.0, fz = fy - lab.z / 200.0;
  auto finv = [](double t) {
    return t * t * t > 0.008856 ? t * t * t : (t - 16.0 / 116.0) / 7.787;
  };
  const glm::dvec3 xyz(kWhite.x * finv(fx), kWhite.y * finv(fy), kWhite.z * finv(fz));
  const double r = 3.2406 * xyz.x - 1.5372 * xyz.y - 0.4986 * xyz.z;
  const double g = -0.9689 * xyz.x + 1.8758 * xyz.y + 0.0415 * xyz.z;
  const double b = 0.0557 * xyz.x - 0.2040 * xyz.y + 1.0570 * xyz.z;
  auto gam = [](double v) {
    return v > 0.0031308 ? 1.055 * std::pow(v, 1 / 2.4) - 0.055 : 12.92 * v;
  };
  return glm::clamp(glm::dvec3(gam(r), gam(g), gam(b)), 0.0, 1.0);
}

glm::dvec3 lab_to_msh(glm::dvec3 lab) {
  const double m = glm::length(lab);
  const double s = m > 0.001 ? std::acos(lab.x / m) : 0.0;
  const double h = s > 0.001 ? std::atan2(lab.z, lab.y) : 0.0;
  return {m, s, h};
}

glm::dvec3 msh_to_lab(glm::dvec3 msh) {
  return {msh.x * std::cos(msh.y), msh.x * std::sin(msh.y) * std::cos(msh.z),
          msh.x * std::sin(msh.y) * std::sin(msh.z)};
}

double angle_diff(double a, double b) {
  double d = std::fabs(a - b);
  while (d >= 2 * kPi) d -= 2 * kPi;
  return d > kPi ? 2 * kPi - d : d;
}

// Moreland's hue spin towards an unsaturated colour of magnitude m_unsat.
double adjust_hue(glm::dvec3 msh, double m_unsat) {
  if (msh.x >= m_unsat - 0.1) return msh.z;
  const double spin =
      msh.y * std::sqrt(m_unsat * m_unsat - msh.x * msh.x) / (msh.x * std::sin(msh.y));
  return msh.z > -kPi / 3 ? msh.z + spin : msh.z - spin;
}

// Moreland's diverging interpolation (as vtkColorTransferFunction's).
glm::dvec3 diverging(glm::dvec3 c1, glm::dvec3 c2, double t) {
  glm::dvec3 m1 = lab_to_msh(rgb_to_lab(c1)), m2 = lab_to_msh(rgb_to_lab(c2));
  if (m1.y > 0.05 && m2.y > 0.05 && angle_diff(m1.z, m2.z) > kPi / 3) {
    const double mid = std::max({m1.x, m2.x, 88.0});
    if (t < 0.5) {
      m2 = {mid, 0.0, 0.0};
      t *= 2.0;
    } else {
      m1 = {mid, 0.0, 0.0};
      t = 2.0 * t - 1.0;
    }
  }
  if (m1.y < 0.05 && m2.y > 0.05) {
    m1.z = adjust_hue(m2, m1.x);
  } else if (m2.y < 0.05 && m1.y > 0.05) {
    m2.z = adjust_hue(m1, m2.x);
  }
  return lab_to_rgb(msh_to_lab((1 - t) * m1 + t * m2));
}

glm::dvec3 interpolate(ColorSpace space, bool wrap, glm::dvec3 a, glm::dvec3 b, double t) {
  switch (space) {
    case ColorSpace::RGB:
      return glm::mix(a, b, t);
    case ColorSpace::Step:
      return t < 0.5 ? a : b;
    case ColorSpace::HSV: {
      glm::dvec3 ha = rgb_to_hsv(a), hb = rgb_to_hsv(b);
      if (wrap && std::fabs(hb.x - ha.x) > 0.5) (ha.x < hb.x ? ha.x : hb.x) += 1.0;
      return glm::clamp(hsv_to_rgb(glm::mix(ha, hb, t)), 0.0, 1.0);
    }
    case ColorSpace::Lab:
      return lab_to_rgb(glm::mix(rgb_to_lab(a), rgb_to_lab(b), t));
    case ColorSpace::Diverging:
      return diverging(a, b, t);
  }
  return a;
}

// vtkPiecewiseFunction between two nodes: `midpoint` moves the half-way
// value, `sharpness` 0 is linear, 1 a step at the midpoint.
double piecewise(double v1, double v2, double midpoint, double sharpness, double t) {
  midpoint = std::clamp(midpoint, 1e-5, 1.0 - 1e-5);
  t = t < midpoint ? 0.5 * t / midpoint : 0.5 + 0.5 * (t - midpoint) / (1.0 - midpoint);
  if (sharpness > 0.99) return t < 0.5 ? v1 : v2;
  if (sharpness < 0.01) return (1 - t) * v1 + t * v2;
  if (t < 0.5) {
    t = 0.5 * std::pow(t * 2.0, 1.0 + 10.0 * sharpness);
  } else if (t > 0.5) {
    t = 1.0 - 0.5 * std::pow((1.0 - t) * 2.0, 1.0 + 10.0 * sharpness);
  }
  const double ss = t * t, sss = ss * t;
  const double h1 = 2 * sss - 3 * ss + 1, h2 = -2 * sss + 3 * ss, h3 = sss - 2 * ss + t,
               h4 = sss - ss;
  const double slope = (1.0 - sharpness) * (v2 - v1);
  const double v = h1 * v1 + h2 * v2 + h3 * slope + h4 * slope;
  return std::clamp(v, std::min(v1, v2), std::max(v1, v2));
}

TransferFunction convert(const json& object, const std::string& source, const std::string& where) {
  const Preset p(object, where);
  p.check_keys();
  const std::vector<double> rgb = p.rows("RGBPoints", 4);
  const bool has_points = object.contains("Points");
  const std::vector<double> pts = has_points ? p.rows("Points", 4) : std::vector<double>{};
  for (std::size_t i = 0; i < rgb.size(); i += 4) {
    for (int c = 1; c <= 3; ++c) {
      if (!(rgb[i + c] >= 0.0 && rgb[i + c] <= 1.0)) {
        p.fail("RGBPoints[" + std::to_string(i + c) + "] is outside [0, 1]");
      }
    }
  }
  for (std::size_t i = 0; i < pts.size(); i += 4) {
    if (!(pts[i + 1] >= 0.0 && pts[i + 1] <= 1.0)) {
      p.fail("Points[" + std::to_string(i + 1) + "]: opacity is outside [0, 1]");
    }
  }
  double lo = rgb.front(), hi = rgb[rgb.size() - 4];
  if (has_points) {
    lo = std::min(lo, pts.front());
    hi = std::max(hi, pts[pts.size() - 4]);
  }
  if (!(hi > lo)) p.fail("RGBPoints and Points span no range (need two distinct x)");
  auto norm = [&](double x) { return std::clamp((x - lo) / (hi - lo), 0.0, 1.0); };

  const ColorSpace space = p.color_space();
  const bool wrap = p.hsv_wrap();
  std::vector<ColorPoint> colors;
  for (std::size_t i = 0; i < rgb.size(); i += 4) {
    const glm::dvec3 c(rgb[i + 1], rgb[i + 2], rgb[i + 3]);
    if (i + 4 >= rgb.size() || space == ColorSpace::RGB) {
      colors.push_back({norm(rgb[i]), c});
      continue;
    }
    const glm::dvec3 next(rgb[i + 5], rgb[i + 6], rgb[i + 7]);
    const double x0 = norm(rgb[i]), x1 = norm(rgb[i + 4]);
    if (space == ColorSpace::Step) {
      // Piecewise constant, switching half-way; the jump gets a ramp of
      // 1e-6 of the domain since positions must increase strictly.
      const double mid = 0.5 * (x0 + x1), eps = std::min(1e-6, 0.25 * (x1 - x0));
      colors.push_back({x0, c});
      colors.push_back({mid - eps, c});
      colors.push_back({mid + eps, next});
      continue;
    }
    for (int k = 0; k < kSubsamples; ++k) {
      const double t = double(k) / kSubsamples;
      // The node itself exactly (colour-space round trips cost ~1e-5).
      colors.push_back({x0 + t * (x1 - x0), k == 0 ? c : interpolate(space, wrap, c, next, t)});
    }
  }

  const double unit = p.opacity_unit();
  auto attenuation_of = [unit](double alpha) {
    return -std::log1p(-std::clamp(alpha, 0.0, kMaxOpacity)) / unit;
  };
  std::vector<AttenuationPoint> attenuation;
  if (!has_points) {
    // ParaView's default opacity for a colour map alone: a ramp 0 to 1.
    for (int k = 0; k <= kSubsamples; ++k) {
      const double x = double(k) / kSubsamples;
      attenuation.push_back({x, attenuation_of(x)});
    }
  } else {
    for (std::size_t i = 0; i < pts.size(); i += 4) {
      const double x0 = norm(pts[i]);
      if (i + 4 >= pts.size()) {
        attenuation.push_back({x0, attenuation_of(pts[i + 1])});
        break;
      }
      const double x1 = norm(pts[i + 4]);
      for (int k = 0; k < kSubsamples; ++k) {
        const double t = double(k) / kSubsamples;
        const double a = piecewise(pts[i + 1], pts[i + 5], pts[i + 2], pts[i + 3], t);
        attenuation.push_back({x0 + t * (x1 - x0), attenuation_of(a)});
      }
    }
  }
  std::optional<std::pair<double, double>> domain;
  if (p.data_positions()) domain = std::make_pair(lo, hi);
  return TransferFunction(std::move(colors), std::move(attenuation), {}, domain, source);
}

std::string name_of(const json& preset) {
  auto it = preset.find("Name");
  return it != preset.end() && it->is_string() ? it->get<std::string>() : "";
}

}  // namespace

bool is_paraview_preset(const json& doc) {
  return (doc.is_array() && !doc.empty() && doc[0].is_object()) ||
         (doc.is_object() && (doc.contains("RGBPoints") || doc.contains("Points") ||
                              doc.contains("ColorSpace") || doc.contains("IndexedColors")));
}

TransferFunction paraview_preset_from_json(const json& doc, const std::string& source,
                                           const std::string& name) {
  if (doc.is_object()) {
    if (!name.empty() && name_of(doc) != name) {
      throw InputError(source + ": no preset named '" + name + "' (the file holds '" +
                       name_of(doc) + "')");
    }
    return convert(doc, source, source + ": ");
  }
  if (doc.empty()) throw InputError(source + ": the list of ParaView presets is empty");
  std::string names;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    if (!doc[i].is_object()) {
      throw InputError(source + ": [" + std::to_string(i) + "] must be a preset object");
    }
    const std::string n = name_of(doc[i]);
    if (name.empty() ? doc.size() == 1 : n == name) {
      const std::string label = n.empty() ? "[" + std::to_string(i) + "]" : n;
      return convert(doc[i], source, source + ": preset '" + label + "': ");
    }
    names += (names.empty() ? "" : ", ") + n;
  }
  if (name.empty()) {
    throw InputError(source + ": holds " + std::to_string(doc.size()) +
                     " presets; choose one with FILE#Name (" + names + ")");
  }
  throw InputError(source + ": no preset named '" + name + "' (" + names + ")");
}

}  // namespace clrender::io
