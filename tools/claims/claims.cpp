#include "claims.hpp"

#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/scene.hpp>
#include <cmath>
#include <glm/geometric.hpp>
#include <map>
#include <utility>

#include "analytic.hpp"  // tools/analytic: ray_box, shared with the tests

namespace clrender::claims {
namespace {

// A gallery scene (tools/gallery/scenes/NAME.json), read as clrender reads it.
Scene gallery_scene(const std::string& name) {
  return read_scene(std::string(CLRENDER_GALLERY_SCENES) + "/" + name + ".json");
}

// Small images of the gallery's scenes: closed-form field, no early ray
// termination (so a ray's alpha is the whole product of its crossings).
RenderSettings base_settings(RenderSettings s, int size) {
  s.width = s.height = size;
  s.field_evaluation = FieldEvaluation::Analytic;
  s.termination_opacity = 1.0;
  return s;
}

// The scene's one isosurface of this value.
Isosurface iso_of(const Scene& scene, double value) {
  for (const Isosurface& iso : scene.tf.iso) {
    if (iso.value == value) return iso;
  }
  throw InputError("claims: the gallery scene has no isosurface " + std::to_string(value));
}

Image render(Device& device, const Volume& volume, const TransferFunction& tf, const Camera& camera,
             const RenderSettings& settings) {
  Renderer renderer(device);
  renderer.set_volume(volume);
  renderer.set_transfer_function(tf);
  return renderer.render(camera, settings);
}

double luminance(const glm::vec4& c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

// Per-crossing opacities of the pixels with the given label (any when < 0).
IntegralPair pair_of(const std::vector<PixelCrossings>& pixels, int label = -1) {
  std::vector<double> standard, scale_invariant;
  for (const PixelCrossings& p : pixels) {
    if (label >= 0 && p.label != label) continue;
    standard.push_back(per_crossing(p.alpha_standard, p.crossings));
    scale_invariant.push_back(per_crossing(p.alpha_scale_invariant, p.crossings));
  }
  return {spread_of(standard), spread_of(scale_invariant)};
}

}  // namespace

Spread spread_of(const std::vector<double>& values) {
  Spread s;
  s.count = values.size();
  if (values.empty()) return s;
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  s.min = *lo;
  s.max = *hi;
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / double(values.size());
  double squares = 0.0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(squares / double(values.size()));
  return s;
}

double per_crossing(double alpha, int crossings) {
  return 1.0 - std::pow(std::max(0.0, 1.0 - alpha), 1.0 / crossings);
}

double standard_peak_alpha(double opacity, double inverse_slope_sum) {
  return 1.0 - std::exp(std::log1p(-opacity) * inverse_slope_sum);
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const Spread sa = spread_of(a), sb = spread_of(b);
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - sa.mean) * (b[i] - sb.mean);
  return sum / (double(a.size()) * sa.std * sb.std);
}

std::vector<PixelCrossings> crossing_pixels(Device& device, const CrossingScene& scene) {
  const Volume& v = scene.volume;
  if (!v.field()) throw InputError("claims: the scene's volume has no closed-form field");
  const ProceduralField& field = *v.field();
  RenderSettings s = scene.settings;
  s.field_evaluation = FieldEvaluation::Analytic;
  s.termination_opacity = 1.0;
  s.silhouette = Silhouette::Off;
  s.shading = Shading::None;
  Renderer renderer(device);
  renderer.set_volume(v);
  renderer.set_transfer_function(TransferFunction::isosurfaces_only({scene.iso}));
  s.integral = Integral::Standard;
  const Image standard = renderer.render(scene.camera, s);
  s.integral = Integral::ScaleInvariant;
  const Image scale_invariant = renderer.render(scene.camera, s);

  // World to the field's native coordinates, as the renderer maps them.
  const glm::dvec3 native_step = (field.domain_hi() - field.domain_lo()) / glm::dvec3(v.dims() - 1);
  auto native = [&](glm::dvec3 w) {
    return field.domain_lo() + (w - v.origin()) / v.spacing() * native_step;
  };
  // d/dxi in transfer-function domains per world unit of the native gradient.
  const glm::dvec3 native_per_world = native_step / v.spacing();
  const auto [tf_lo, tf_hi] =
      TransferFunction::isosurfaces_only({}).domain_or(v.value_min(), v.value_max());
  const glm::dvec3 spacing = v.spacing();
  const double step = s.step_voxels * std::min({spacing.x, spacing.y, spacing.z});
  const RayFrame frame =
      make_ray_frame(scene.camera, v.box_min(), v.box_max(), double(s.width) / double(s.height));
  std::vector<PixelCrossings> out;
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      glm::dvec3 o, u;
      frame.ray(x, y, s.width, s.height, o, u);
      double x0, x1;
      if (!test::ray_box(o, u, v.box_min(), v.box_max(), x0, x1)) continue;
      // The renderer's crossing rule: min(s_f, s_b) < iso <= max(s_f, s_b).
      const int n = int(std::ceil((x1 - x0) / (step / 4.0)));
      const double h = (x1 - x0) / n;
      double prev = field.value(native(o + x0 * u)) - scene.iso.value;
      std::vector<double> at;
      double inverse_slopes = 0.0;
      int label = 0;
      bool mixed = false;
      for (int i = 1; i <= n; ++i) {
        const double xi = x0 + h * i;
        const double cur = field.value(native(o + xi * u)) - scene.iso.value;
        if ((prev >= 0.0) != (cur >= 0.0)) {
          const double xc = xi - h * cur / (cur - prev);
          const glm::dvec3 p = native(o + xc * u);
          const int l = scene.label ? scene.label(p) : 0;
          inverse_slopes +=
              (tf_hi - tf_lo) / std::abs(glm::dot(field.gradient(p), native_per_world * u));
          if (!at.empty() && l != label) mixed = true;
          label = l;
          at.push_back(xc);
        }
        prev = cur;
      }
      if (at.empty() || mixed) continue;
      bool separated = true;
      for (std::size_t i = 1; i < at.size(); ++i) separated &= at[i] - at[i - 1] > 2.0 * step;
      if (!separated) continue;
      const glm::vec4 c = scale_invariant.at(x, y);
      double colour_error = 0.0;
      for (int k = 0; k < 3; ++k) {
        colour_error = std::max(colour_error, std::abs(double(c[k]) - c.a * scene.iso.rgb[k]));
      }
      out.push_back({x, y, int(at.size()), label, standard.at(x, y).a, c.a, inverse_slopes,
                     colour_error});
    }
  }
  return out;
}

CopiesClaim measure_coulomb_copies(Device& device, int size,
                                   std::optional<Classification> classification) {
  // Gallery 1(b, c): the red isosurface.
  const Scene gallery = gallery_scene("fig1c_scale_invariant");
  const std::vector<CoulombCharge> charges = coulomb_charges();
  CrossingScene scene{load_volume(gallery),
                      iso_of(gallery, 5.0),
                      {},
                      base_settings(gallery.settings, size),
                      nullptr};
  scene.settings.step_voxels = 0.25;  // the standard integral's narrow peak needs it (as 1(b))
  if (classification) scene.settings.classification = *classification;
  // A crossing belongs to the charge nearest in units of its scale.
  scene.label = [&](glm::dvec3 p) {
    int best = 0;
    for (int k = 1; k < int(charges.size()); ++k) {
      if (glm::length(p - charges[k].centre) / charges[k].scale <
          glm::length(p - charges[best].centre) / charges[best].scale) {
        best = k;
      }
    }
    return best;
  };
  const glm::dvec3 lo = scene.volume.box_min(), hi = scene.volume.box_max();
  const double diameter = glm::length(hi - lo);
  CopiesClaim claim;
  claim.iso_opacity = scene.iso.opacity;
  std::vector<std::map<std::pair<int, int>, PixelCrossings>> views;
  for (int k = 0; k < int(charges.size()); ++k) {
    // Orthographic, centred on charge k, a view 0.9 lambda high: the copies
    // fill the same pixels (world = native coordinates for this volume).
    scene.camera = Camera{};
    scene.camera.projection = Projection::Orthographic;
    scene.camera.explicit_eye = true;
    scene.camera.look_at = charges[k].centre;
    scene.camera.eye = charges[k].centre + glm::dvec3(0.0, 0.0, 3.0);
    scene.camera.zoom = diameter / (0.9 * charges[k].scale);
    std::vector<PixelCrossings> pixels = crossing_pixels(device, scene);
    pixels.erase(std::remove_if(pixels.begin(), pixels.end(),
                                [&](const PixelCrossings& p) { return p.label != k; }),
                 pixels.end());
    for (const PixelCrossings& p : pixels) {
      claim.colour_error_scale_invariant =
          std::max(claim.colour_error_scale_invariant, p.colour_error_scale_invariant);
    }
    claim.scale.push_back(charges[k].scale);
    claim.per_crossing.push_back(pair_of(pixels));
    auto& view = views.emplace_back();
    for (const PixelCrossings& p : pixels) view[{p.x, p.y}] = p;
  }
  for (const auto& [xy, p0] : views[0]) {
    bool everywhere = true;
    for (std::size_t k = 1; k < views.size(); ++k) {
      const auto it = views[k].find(xy);
      everywhere &= it != views[k].end() && it->second.crossings == p0.crossings;
    }
    if (!everywhere) continue;
    ++claim.corresponding_pixels;
    for (std::size_t k = 1; k < views.size(); ++k) {
      const PixelCrossings& p = views[k].at(xy);
      claim.corresponding_max_diff_standard = std::max(
          claim.corresponding_max_diff_standard, std::abs(p.alpha_standard - p0.alpha_standard));
      claim.corresponding_max_diff_scale_invariant =
          std::max(claim.corresponding_max_diff_scale_invariant,
                   std::abs(p.alpha_scale_invariant - p0.alpha_scale_invariant));
    }
  }
  return claim;
}

GradientClaim measure_marschner_lobb(Device& device, int size,
                                     std::optional<Classification> classification) {
  // Gallery 8(a, b): elevation 55, step 0.25 for the standard integral.
  const Scene gallery = gallery_scene("fig8a_ml_standard");
  CrossingScene scene{load_volume(gallery), iso_of(gallery, 0.5), gallery.camera,
                      base_settings(gallery.settings, size), nullptr};
  if (classification) scene.settings.classification = *classification;
  const std::vector<PixelCrossings> pixels = crossing_pixels(device, scene);
  std::vector<double> rendered, predicted;
  double colour_error = 0.0;
  for (const PixelCrossings& p : pixels) colour_error = std::max(colour_error, p.colour_error_scale_invariant);
  for (const PixelCrossings& p : pixels) {
    rendered.push_back(per_crossing(p.alpha_standard, p.crossings));
    predicted.push_back(
        per_crossing(standard_peak_alpha(scene.iso.opacity, p.inverse_slope_sum), p.crossings));
  }
  std::vector<double> error;
  for (std::size_t i = 0; i < rendered.size(); ++i) error.push_back(std::abs(rendered[i] - predicted[i]));
  std::sort(error.begin(), error.end());
  const auto quantile = [&](double q) {
    return error.empty() ? 0.0 : error[std::size_t(q * double(error.size() - 1))];
  };
  return {scene.iso.opacity, pair_of(pixels), correlation(rendered, predicted), quantile(0.5),
          quantile(0.9), colour_error};
}

RingClaim measure_hydrogen_ring(Device& device, int size) {
  // Gallery 8(c, d): azimuth 90, elevation 20, the native domain [-20, 20]³
  // scaled to [-1, 1]³ like the other fields (at [-20, 20]³ the standard
  // integral's peak makes every crossing opaque). The density's angular
  // factor (3 cos²θ - 1)² = q² / r⁴ with q = 2z² - x² - y²: lobes are q > 0.
  const Scene gallery = gallery_scene("fig8c_hydrogen_standard");
  CrossingScene scene{load_volume(gallery), iso_of(gallery, 0.05), gallery.camera,
                      base_settings(gallery.settings, size), nullptr};
  scene.label = [](glm::dvec3 p) { return 2.0 * p.z * p.z - p.x * p.x - p.y * p.y > 0.0 ? 1 : 0; };
  const std::vector<PixelCrossings> pixels = crossing_pixels(device, scene);
  return {scene.iso.opacity, pair_of(pixels, 0), pair_of(pixels, 1)};
}

std::vector<StackError> measure_isosurface_stack(Device& device, int size,
                                                 const std::vector<int>& counts) {
  // Gallery 3(a): tools/gallery/scenes/constant_tf.json, tau = 4 on [0, 1/4].
  const Scene gallery = gallery_scene("fig3a_constant");
  const Volume volume = load_volume(gallery);
  const TransferFunction box = load_transfer_function(gallery, volume);
  const glm::dvec3 rgb = box.color_points().at(0).rgb;
  const double tau = box.attenuation_points().at(0).tau, top = box.attenuation_points().at(1).x;
  const RenderSettings settings = base_settings(gallery.settings, size);
  const Camera camera = gallery.camera;
  const Image target = render(device, volume, box, camera, settings);
  const double lo = volume.value_min(), hi = volume.value_max();
  std::vector<StackError> out;
  for (int n : counts) {
    std::vector<Isosurface> isos;
    for (int i = 0; i < n; ++i) {
      const double x = top * (i + 0.5) / n;  // normalised: midpoints of N equal slabs
      isos.push_back({lo + x * (hi - lo), 1.0 - std::exp(-tau * top / n), rgb});
    }
    const Image stack =
        render(device, volume, TransferFunction::isosurfaces_only(isos), camera, settings);
    StackError e{n, 0.0, 0.0};
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const double d = std::abs(double(stack.at(x, y).a) - double(target.at(x, y).a));
        e.mean_abs += d;
        e.max_abs = std::max(e.max_abs, d);
      }
    }
    e.mean_abs /= double(size) * size;
    out.push_back(e);
  }
  return out;
}

BacklightClaim measure_backlight(Device& device, int size, glm::dvec3 light_direction) {
  // Gallery 6(b, d): exact silhouettes, one light behind the volume.
  const Scene gallery = gallery_scene("fig6b_backlight_phong");
  const Volume volume = load_volume(gallery);
  const TransferFunction tf = load_transfer_function(gallery, volume);
  RenderSettings settings = base_settings(gallery.settings, size);
  const double intensity = settings.lights.at(0).intensity;
  settings.lights.at(0).direction = light_direction;
  settings.lights.at(0).intensity = 0.0;  // first the ambient term alone
  const Camera camera = gallery.camera;
  Renderer renderer(device);
  renderer.set_volume(volume);
  renderer.set_transfer_function(tf);
  const Image ambient = renderer.render(camera, settings);
  settings.lights[0].intensity = intensity;
  const Image phong = renderer.render(camera, settings);
  settings.shading = Shading::Transmissive;
  const Image transmissive = renderer.render(camera, settings);
  BacklightClaim claim;
  std::vector<double> base, phong_gain, transmissive_gain;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      if (ambient.at(x, y).a < 1e-3) continue;
      const double a = luminance(ambient.at(x, y));
      base.push_back(a);
      phong_gain.push_back(luminance(phong.at(x, y)) - a);
      transmissive_gain.push_back(luminance(transmissive.at(x, y)) - a);
    }
  }
  claim.pixels = base.size();
  claim.ambient_mean = spread_of(base).mean;
  claim.phong_gain = spread_of(phong_gain);
  claim.transmissive_gain = spread_of(transmissive_gain);
  return claim;
}

}  // namespace clrender::claims
