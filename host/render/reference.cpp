// The CPU reference renderer: docs/theory.md evaluated in double precision,
// deliberately written without sharing code with the kernels (it shares
// only the camera frame, which unit tests check on their own). The tests use
// it as the oracle for the OpenCL kernels and check it against analytic
// answers.
#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>

#include "render/kernel_params.hpp"
#include "render/preintegration.hpp"
#include "render/reference_sampler.hpp"

namespace clrender {
using detail::ReferenceSampler;
using detail::Sample;

namespace {

// Slab test against the volume's box in world space, then against the
// clipping planes and the crop box (straight from the settings).
bool clip(glm::dvec3 o, glm::dvec3 u, glm::dvec3 lo, glm::dvec3 hi, const RenderSettings& s,
          double& x_near, double& x_far) {
  x_near = 0.0;
  x_far = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (u[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double t0 = (lo[a] - o[a]) / u[a], t1 = (hi[a] - o[a]) / u[a];
    if (t0 > t1) std::swap(t0, t1);
    x_near = std::max(x_near, t0);
    x_far = std::min(x_far, t1);
  }
  if (s.crop) {
    for (int a = 0; a < 3; ++a) {
      const double c_lo = s.crop->lo[a], c_hi = s.crop->hi[a];
      if (u[a] == 0.0) {
        if (o[a] < c_lo || o[a] > c_hi) return false;
        continue;
      }
      const double t0 = (c_lo - o[a]) / u[a], t1 = (c_hi - o[a]) / u[a];
      x_near = std::max(x_near, std::min(t0, t1));
      x_far = std::min(x_far, std::max(t0, t1));
    }
  }
  for (const ClipPlane& p : s.clip_planes) {
    // n . (o + x u) <= D
    const double along = glm::dot(p.normal, u), room = p.offset - glm::dot(p.normal, o);
    if (along == 0.0) {
      if (room < 0.0) return false;
    } else if (along > 0.0) {
      x_far = std::min(x_far, room / along);
    } else {
      x_near = std::max(x_near, room / along);
    }
  }
  return x_far > x_near;
}

// What a ray accumulates: the premultiplied colour and opacity, and the
// depth output, the distance x where the opacity first reaches `threshold`.
struct RefRay {
  glm::dvec4 acc{0.0};
  double threshold = 0.5;
  double depth = std::numeric_limits<double>::infinity();

  // After a contribution over [x0, x1] took the opacity from a0 to acc.a:
  // within it the opacity is taken as that of a uniform medium,
  // 1 - (1 - a)^(t), t the fraction of the stretch, relative to a0.
  void note_depth(double a0, double x0, double x1) {
    if (!(a0 < threshold && acc.a >= threshold)) return;
    const double need = (threshold - a0) / (1.0 - a0), got = (acc.a - a0) / (1.0 - a0);
    const double t = got >= 1.0 ? (need >= 1.0 ? 1.0 : 0.0) : std::log1p(-need) / std::log1p(-got);
    depth = x0 + (x1 - x0) * std::clamp(t, 0.0, 1.0);
  }
};

// Quadrature steps for a segment spanning `extent` of the normalised domain:
// fine enough for the narrow peaks the tests use.
int steps_for(double extent) { return 8 + int(4000.0 * std::abs(extent)); }

struct NormalisedIso {
  double value, opacity;
  glm::dvec3 rgb;
};

// Silhouettes (docs/theory.md §7) and illumination (§8) of one contribution, then
// compositing; the double-precision counterpart of kernels/shade.clh.
class Shader {
 public:
  Shader(const RenderSettings& s, const RayFrame& frame) : s_(s) {
    std::vector<Light> lights = s.lights;
    if (lights.empty()) lights.push_back(Light{});
    const glm::dvec3 right = glm::normalize(frame.right), up = glm::normalize(frame.up);
    for (const Light& l : lights) {
      const glm::dvec3 d = l.camera_relative ? l.direction.x * right + l.direction.y * up -
                                                   l.direction.z * frame.forward
                                             : l.direction;
      lights_.push_back({glm::normalize(d), l.rgb * l.intensity});
    }
  }

  bool shaped() const { return s_.shading != Shading::None || s_.silhouette != Silhouette::Off; }

  static double factor(double grad_len, double grad_along) {
    if (grad_len <= 0.0) return 1.0;
    return std::clamp(grad_len / std::max(grad_along, grad_len / kMaxSilhouetteFactor), 1.0,
                      kMaxSilhouetteFactor);
  }

  // `assoc` = alpha C_diff; `vn` the sign of v . grad; v towards the viewer;
  // the contribution spans [x0, x1] along the ray.
  void contribute(RefRay& ray, glm::dvec3 assoc, double alpha, double g, glm::dvec3 grad,
                  double vn, glm::dvec3 v, double x0, double x1) const {
    if (s_.silhouette != Silhouette::Off && alpha > 0.0) {
      const double enhanced = s_.silhouette == Silhouette::Exact ? 1.0 - std::pow(1.0 - alpha, g)
                                                                 : std::min(1.0, alpha * g);
      assoc *= enhanced / alpha;
      alpha = enhanced;
    }
    const double a0 = ray.acc.a;
    detail::composite_reference(ray.acc, shade(assoc, alpha, grad, vn, v), alpha);
    ray.note_depth(a0, x0, x1);
  }

 private:
  glm::dvec3 shade(glm::dvec3 assoc, double alpha, glm::dvec3 grad, double vn, glm::dvec3 v) const {
    if (s_.shading == Shading::None) return assoc;
    glm::dvec3 out = s_.ambient * assoc;
    const double len = glm::length(grad);
    const double p = s_.shininess;
    auto power = [p](double x) { return p > 0.0 ? std::pow(std::max(0.0, x), p) : 1.0; };
    for (const auto& [l, intensity] : lights_) {
      if (len <= 0.0) {
        out += intensity * assoc;
        continue;
      }
      const glm::dvec3 n = grad / len;
      const double ln = glm::dot(l, n);
      if (ln * vn > 0.0) {  // light and viewer on the same side: reflection
        const glm::dvec3 r = 2.0 * ln * n - l;
        out += intensity * (assoc * std::abs(ln) + alpha * power(glm::dot(r, v)) * s_.specular);
      } else if (ln * vn < 0.0 && s_.shading != Shading::Phong) {  // transmission
        const double spec = s_.shading == Shading::Transmissive ? power(-glm::dot(l, v)) : 0.0;
        out += intensity * (1.0 - alpha) * (std::abs(ln) + spec) * assoc;
      }
    }
    return out;
  }

  const RenderSettings& s_;
  std::vector<std::pair<glm::dvec3, glm::dvec3>> lights_;
};

// One segment between two samples: values (normalised), world gradients,
// where the samples are along the ray, length, direction.
struct RefSegment {
  double s_f, s_b;
  glm::dvec3 g_f, g_b;
  double x_f, x_b;
  double len;
  glm::dvec3 u;
};

// The segment s_f -> s_b of the scale-invariant integral: its continuous part
// by quadrature of the definition (when `continuous`), cut at the
// isosurfaces it crosses, each of which contributes exactly its opacity
// (docs/theory.md §6).
void composite_segment(RefRay& ray, const TransferFunction& tf,
                       const std::vector<NormalisedIso>& isos, const RefSegment& seg,
                       bool continuous, const Shader& shader, double scale) {
  const double s_f = seg.s_f, s_b = seg.s_b;
  const double vn = s_f > s_b ? 1.0 : (s_f < s_b ? -1.0 : 0.0);
  std::vector<const NormalisedIso*> crossed;
  for (const NormalisedIso& iso : isos) {
    if (std::min(s_f, s_b) < iso.value && iso.value <= std::max(s_f, s_b)) crossed.push_back(&iso);
  }
  std::sort(crossed.begin(), crossed.end(), [&](const NormalisedIso* a, const NormalisedIso* b) {
    return s_b > s_f ? a->value < b->value : a->value > b->value;
  });
  const auto fraction = [&](double s) { return s_b != s_f ? (s - s_f) / (s_b - s_f) : 0.0; };
  const auto at = [&](double s) { return seg.x_f + (seg.x_b - seg.x_f) * fraction(s); };
  double from = s_f;
  auto span = [&](double to) {
    if (!continuous || to == from) return;
    // Values outside the domain hold the end values of the transfer
    // function, as the kernels' clamped lookups do.
    const double a = std::clamp(from, 0.0, 1.0), b = std::clamp(to, 0.0, 1.0);
    if (a == b) return;
    const glm::dvec4 c = detail::reference_scale_invariant_entry(tf, a, b, steps_for(b - a));
    const glm::dvec3 g = glm::mix(seg.g_f, seg.g_b, 0.5 * (fraction(from) + fraction(to)));
    const double factor = Shader::factor(glm::length(g) * scale, std::abs(s_b - s_f) / seg.len);
    shader.contribute(ray, glm::dvec3(c), c.a, factor, g, vn, -seg.u, at(from), at(to));
  };
  for (const NormalisedIso* iso : crossed) {
    span(iso->value);
    const glm::dvec3 g = glm::mix(seg.g_f, seg.g_b, fraction(iso->value));
    const double factor = Shader::factor(glm::length(g), std::abs(glm::dot(g, seg.u)));
    shader.contribute(ray, iso->rgb * iso->opacity, iso->opacity, factor, g, vn, -seg.u,
                      at(iso->value), at(iso->value));
    from = iso->value;
  }
  span(s_b);
}

// Blend modes, independently of the kernel's Hermite segments: the ray is
// cut into pieces on which the field is a cubic in xi, found exactly and
// maximised or integrated exactly. On a voxel grid the pieces are the
// stretches between the ray's crossings of voxel planes (inside a cell the
// trilinear field along a line is a cubic); an analytic field is cut into
// pieces of d / 16, on which the cubic is an approximation. Each piece's
// cubic goes through four samples, at its ends and thirds; its extremes
// are the ends and the roots of its derivative, its integral Simpson's 3/8
// rule (exact for cubics). Returns the max, min or mean, data units, and
// sets `where` to the distance of the extreme (the nearest where several tie;
// for the mean, the entry).
double reference_blend_value(const ReferenceSampler& sampler, const Volume& volume, bool analytic,
                             Blend blend, glm::dvec3 o, glm::dvec3 u, double x_near, double x_far,
                             double d, double& where) {
  std::vector<double> cuts = {x_near, x_far};
  if (analytic) {
    const int n = int(std::ceil((x_far - x_near) / (d / 16.0)));
    for (int i = 1; i < n; ++i) cuts.push_back(x_near + (x_far - x_near) * i / n);
  } else {
    const glm::dvec3 idx_o = (o - volume.origin()) / volume.spacing();
    const glm::dvec3 idx_u = u / volume.spacing();
    for (int a = 0; a < 3; ++a) {
      if (idx_u[a] == 0.0) continue;
      const double p0 = idx_o[a] + x_near * idx_u[a], p1 = idx_o[a] + x_far * idx_u[a];
      for (int k = int(std::ceil(std::min(p0, p1))); k <= int(std::floor(std::max(p0, p1))); ++k) {
        const double x = (k - idx_o[a]) / idx_u[a];
        if (x > x_near && x < x_far) cuts.push_back(x);
      }
    }
  }
  std::sort(cuts.begin(), cuts.end());
  const auto value = [&](double x) { return sampler.at(o + x * u).value; };
  double best = value(x_near), integral = 0.0;
  where = x_near;
  const auto consider = [&](double v, double x) {
    if (blend == Blend::Max ? v > best : v < best) {
      best = v;
      where = x;
    }
  };
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double xa = cuts[i], xb = cuts[i + 1], len = xb - xa;
    if (len <= 0.0) continue;
    const double f0 = value(xa), f1 = value(xa + len / 3.0), f2 = value(xb - len / 3.0),
                 f3 = value(xb);
    if (blend == Blend::Average) {
      integral += len * (f0 + 3.0 * f1 + 3.0 * f2 + f3) / 8.0;
      continue;
    }
    // p(t) = c0 + c1 t + c2 t^2 + c3 t^3 through (0, f0), (1/3, f1), (2/3, f2),
    // (1, f3), from its finite differences.
    const double c3 = 4.5 * (f3 - 3.0 * f2 + 3.0 * f1 - f0);
    const double c2 = 4.5 * (f2 - 2.0 * f1 + f0) - c3;
    const double c1 = 3.0 * (f1 - f0) - c2 / 3.0 - c3 / 9.0;
    const auto p = [&](double t) { return f0 + t * (c1 + t * (c2 + t * c3)); };
    // Stationary points inside the piece, then its far end, in order along the ray.
    std::vector<double> ts;
    const double A = 3.0 * c3, B = 2.0 * c2, C = c1;
    if (std::abs(A) > 1e-14 * (std::abs(B) + std::abs(C))) {
      const double disc = B * B - 4.0 * A * C;
      if (disc >= 0.0) {
        for (double t : {(-B + std::sqrt(disc)) / (2.0 * A), (-B - std::sqrt(disc)) / (2.0 * A)}) {
          if (t > 0.0 && t < 1.0) ts.push_back(t);
        }
      }
    } else if (B != 0.0) {
      const double t = -C / B;
      if (t > 0.0 && t < 1.0) ts.push_back(t);
    }
    std::sort(ts.begin(), ts.end());
    for (double t : ts) consider(p(t), xa + t * len);
    consider(f3, xb);
  }
  return blend == Blend::Average ? integral / (x_far - x_near) : best;
}

}  // namespace

Image render_reference(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                       const RenderSettings& settings) {
  settings.validate();
  const bool analytic = settings.field_evaluation == FieldEvaluation::Analytic;
  if (analytic && !volume.field()) {
    throw InputError("analytic field evaluation needs a built-in procedural volume");
  }
  const ReferenceSampler sampler(volume, analytic);
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(),
                                        double(settings.width) / settings.height);
  // Not a structured binding: lambdas below capture lo, which C++17 (and
  // so clang) does not allow for bindings.
  const std::pair<double, double> domain = tf.domain_or(volume.value_min(), volume.value_max());
  const double lo = domain.first, hi = domain.second;
  const double scale = 1.0 / (hi - lo);
  const double d = detail::step_world(volume, settings);
  const bool scale_invariant = settings.integral == Integral::ScaleInvariant;
  const bool preintegrated = settings.classification == Classification::Preintegrated;
  const TransferFunction eff = detail::effective_transfer_function(tf, volume, settings);
  const Shader shader(settings, frame);
  std::vector<NormalisedIso> isos;
  if (scale_invariant) {
    for (const Isosurface& iso : tf.isosurfaces()) {
      if (iso.opacity > 0.0) isos.push_back({(iso.value - lo) * scale, iso.opacity, iso.rgb});
    }
  }
  const auto normalised = [&](const Sample& s) { return (s.value - lo) * scale; };

  Image image(settings.width, settings.height);
  const bool blend = settings.blend != Blend::Composite;
  if (blend) image.value.assign(image.rgba.size() / 4, std::numeric_limits<float>::quiet_NaN());
  image.depth.assign(image.rgba.size() / 4, std::numeric_limits<float>::infinity());
  for (int py = 0; py < settings.height; ++py) {
    for (int px = 0; px < settings.width; ++px) {
      glm::dvec3 o, u;
      frame.ray(px, py, settings.width, settings.height, o, u);
      double x_near, x_far;
      RefRay ray;
      ray.threshold = settings.depth_threshold;
      glm::dvec4& acc = ray.acc;
      const bool hit = clip(o, u, volume.box_min(), volume.box_max(), settings, x_near, x_far);
      if (blend && hit) {
        // Colour of the transfer function at the value, opacity
        // 1 - exp(-tau(value)); isosurfaces play no part.
        const double v = reference_blend_value(sampler, volume, analytic, settings.blend, o, u,
                                               x_near, x_far, d, ray.depth);
        const double t = std::clamp((v - lo) * scale, 0.0, 1.0);
        const double alpha = 1.0 - std::exp(-tf.attenuation(t));
        acc = glm::dvec4(tf.color(t) * alpha, alpha);
        image.value[std::size_t(py) * settings.width + px] = float(v);
      } else if (!blend && hit) {
        const int segments = int(std::ceil((x_far - x_near) / d));
        RefSegment seg{0.0, 0.0, glm::dvec3(0.0), glm::dvec3(0.0), 0.0, 0.0, 0.0, u};
        if (preintegrated) {
          // Segment ends are sampled; s is taken linear between them.
          Sample end = sampler.at(o + x_near * u);
          seg.s_b = normalised(end);
          seg.g_b = end.grad_world;
          for (int i = 0; i < segments && acc.a < settings.termination_opacity; ++i) {
            const double xa = x_near + i * d;
            const double xb = std::min(xa + d, x_far);
            end = sampler.at(o + xb * u);
            seg.s_f = seg.s_b;
            seg.g_f = seg.g_b;
            seg.s_b = normalised(end);
            seg.g_b = end.grad_world;
            seg.x_f = xa;
            seg.x_b = xb;
            seg.len = xb - xa;
            if (scale_invariant) {
              composite_segment(ray, eff, isos, seg, true, shader, scale);
            } else {
              const double a = std::clamp(seg.s_f, 0.0, 1.0), b = std::clamp(seg.s_b, 0.0, 1.0);
              const glm::dvec4 c =
                  detail::reference_standard_entry(eff, a, b, seg.len, steps_for(b - a));
              const glm::dvec3 g = 0.5 * (seg.g_f + seg.g_b);
              const double vn = seg.s_f != seg.s_b ? (seg.s_f > seg.s_b ? 1.0 : -1.0)
                                                   : -std::copysign(1.0, glm::dot(g, u));
              shader.contribute(ray, glm::dvec3(c), c.a, 1.0, g, vn, -u, xa, xb);
            }
          }
        } else {
          if (!isos.empty()) {
            const Sample entry = sampler.at(o + x_near * u);
            seg.s_b = normalised(entry);
            seg.g_b = entry.grad_world;
            seg.x_b = x_near;
          }
          for (int i = 0; i < segments && acc.a < settings.termination_opacity; ++i) {
            const double xa = x_near + i * d;
            const double len = std::min(xa + d, x_far) - xa;
            const double x = xa + 0.5 * len;
            const Sample s = sampler.at(o + x * u);
            const double t = normalised(s);
            if (!isos.empty()) {
              seg.s_f = seg.s_b;
              seg.g_f = seg.g_b;
              seg.x_f = seg.x_b;
              seg.s_b = t;
              seg.g_b = s.grad_world;
              seg.x_b = x;
              composite_segment(ray, eff, isos, seg, false, shader, scale);
            }
            const double tau = eff.attenuation(t);
            // Scale-invariant: attenuation per unit of the normalised data
            // value, times |d t / d xi| (K 8-11); standard: per unit length.
            const double along = std::abs(glm::dot(s.grad_world, u)) * scale;
            const double depth = scale_invariant ? tau * along * len : tau * len;
            const double alpha = 1.0 - std::exp(-depth);
            const double factor = Shader::factor(glm::length(s.grad_world) * scale, along);
            const double vn = -std::copysign(1.0, glm::dot(s.grad_world, u));
            shader.contribute(ray, eff.color(t) * alpha, alpha, factor, s.grad_world,
                              glm::dot(s.grad_world, u) != 0.0 ? vn : 0.0, -u, xa, xa + len);
          }
          if (!isos.empty() && acc.a < settings.termination_opacity) {
            const Sample exit = sampler.at(o + x_far * u);
            seg.s_f = seg.s_b;
            seg.g_f = seg.g_b;
            seg.x_f = seg.x_b;
            seg.s_b = normalised(exit);
            seg.g_b = exit.grad_world;
            seg.x_b = x_far;
            composite_segment(ray, eff, isos, seg, false, shader, scale);
          }
        }
      }
      // Camera-space depth: along the viewing direction.
      image.depth[std::size_t(py) * settings.width + px] =
          hit ? float(ray.depth * glm::dot(u, glm::normalize(frame.forward)))
              : std::numeric_limits<float>::infinity();
      float* p = &image.rgba[(std::size_t(py) * settings.width + px) * 4];
      p[0] = float(acc.r);
      p[1] = float(acc.g);
      p[2] = float(acc.b);
      p[3] = float(acc.a);
    }
  }
  return image;
}

}  // namespace clrender
