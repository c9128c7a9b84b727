// The CPU reference renderer: math.md evaluated in double precision,
// deliberately written without sharing code with the kernels (it shares
// only the camera frame, which unit tests check on their own). The tests use
// it as the oracle for the OpenCL kernels and check it against analytic
// answers.
#include <clrender/error.hpp>
#include <clrender/renderer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "render/kernel_params.hpp"
#include "render/preintegration.hpp"

namespace clrender {
namespace {

struct Sample {
  double value;
  glm::dvec3 grad_world;  // gradient of the data value, per world unit
};

class ReferenceSampler {
 public:
  ReferenceSampler(const Volume& v, bool analytic) : v_(v), analytic_(analytic) {}

  Sample at(glm::dvec3 world) const {
    const glm::dvec3 idx = (world - v_.origin()) / v_.spacing();
    if (analytic_) {
      const ProceduralField& f = *v_.field();
      const glm::dvec3 step = (f.domain_hi() - f.domain_lo()) / glm::dvec3(v_.dims() - 1);
      const glm::dvec3 p = f.domain_lo() + idx * step;
      return {f.value(p), f.gradient(p) * step / v_.spacing()};
    }
    // Trilinear interpolation and its exact derivative.
    glm::ivec3 i0;
    glm::dvec3 t;
    for (int a = 0; a < 3; ++a) {
      i0[a] = std::clamp(int(std::floor(idx[a])), 0, v_.dims()[a] - 2);
      t[a] = std::clamp(idx[a] - i0[a], 0.0, 1.0);
    }
    double value = 0.0;
    glm::dvec3 grad_idx(0.0);
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
      const double s = v_.voxel(i0.x + dx, i0.y + dy, i0.z + dz);
      const double wx = dx ? t.x : 1.0 - t.x, wy = dy ? t.y : 1.0 - t.y,
                   wz = dz ? t.z : 1.0 - t.z;
      value += s * wx * wy * wz;
      grad_idx.x += s * (dx ? 1.0 : -1.0) * wy * wz;
      grad_idx.y += s * wx * (dy ? 1.0 : -1.0) * wz;
      grad_idx.z += s * wx * wy * (dz ? 1.0 : -1.0);
    }
    return {value, grad_idx / v_.spacing()};
  }

 private:
  const Volume& v_;
  bool analytic_;
};

// Slab test against the volume's box in world space.
bool clip(glm::dvec3 o, glm::dvec3 u, glm::dvec3 lo, glm::dvec3 hi, double& x_near,
          double& x_far) {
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
  return x_far > x_near;
}

void composite(glm::dvec4& acc, glm::dvec3 assoc, double alpha) {
  const double w = 1.0 - acc.a;
  acc.r += w * assoc.r;
  acc.g += w * assoc.g;
  acc.b += w * assoc.b;
  acc.a += w * alpha;
}

void composite(glm::dvec4& acc, const glm::dvec4& premultiplied) {
  composite(acc, glm::dvec3(premultiplied), premultiplied.a);
}

// Quadrature steps for a segment spanning `extent` of the normalised domain:
// fine enough for the narrow peaks the tests use.
int steps_for(double extent) { return 8 + int(4000.0 * std::abs(extent)); }

struct NormalisedIso {
  double value, opacity;
  glm::dvec3 rgb;
};

// The segment s_f -> s_b of the scale-invariant integral: its continuous part
// by quadrature of the definition (when `continuous`), cut at the
// isosurfaces it crosses, each of which contributes exactly its opacity
// (math.md §5).
void composite_segment(glm::dvec4& acc, const TransferFunction& tf,
                       const std::vector<NormalisedIso>& isos, double s_f, double s_b,
                       bool continuous) {
  std::vector<const NormalisedIso*> crossed;
  for (const NormalisedIso& iso : isos) {
    if (std::min(s_f, s_b) < iso.value && iso.value <= std::max(s_f, s_b)) crossed.push_back(&iso);
  }
  std::sort(crossed.begin(), crossed.end(), [&](const NormalisedIso* a, const NormalisedIso* b) {
    return s_b > s_f ? a->value < b->value : a->value > b->value;
  });
  double from = s_f;
  auto span = [&](double to) {
    if (!continuous || to == from) return;
    // Values outside the domain hold the end values of the transfer
    // function, as the kernels' clamped lookups do.
    const double a = std::clamp(from, 0.0, 1.0), b = std::clamp(to, 0.0, 1.0);
    if (a != b) composite(acc, detail::reference_scale_invariant_entry(tf, a, b, steps_for(b - a)));
  };
  for (const NormalisedIso* iso : crossed) {
    span(iso->value);
    composite(acc, iso->rgb * iso->opacity, iso->opacity);
    from = iso->value;
  }
  span(s_b);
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
  const auto [lo, hi] = tf.domain_or(volume.value_min(), volume.value_max());
  const double scale = 1.0 / (hi - lo);
  const double d = detail::step_world(volume, settings);
  const bool scale_invariant = settings.integral == Integral::ScaleInvariant;

  const bool preintegrated = settings.classification == Classification::Preintegrated;
  const TransferFunction eff = detail::effective_transfer_function(tf, volume, settings);
  std::vector<NormalisedIso> isos;
  if (scale_invariant) {
    for (const Isosurface& iso : tf.isosurfaces()) {
      if (iso.opacity > 0.0) isos.push_back({(iso.value - lo) * scale, iso.opacity, iso.rgb});
    }
  }
  const auto normalised = [&](const Sample& s) { return (s.value - lo) * scale; };

  Image image(settings.width, settings.height);
  for (int py = 0; py < settings.height; ++py) {
    for (int px = 0; px < settings.width; ++px) {
      glm::dvec3 o, u;
      frame.ray(px, py, settings.width, settings.height, o, u);
      double x_near, x_far;
      glm::dvec4 acc(0.0);
      if (clip(o, u, volume.box_min(), volume.box_max(), x_near, x_far)) {
        const int segments = int(std::ceil((x_far - x_near) / d));
        if (preintegrated) {
          // Segment ends are sampled; s is taken linear between them.
          double s_f = normalised(sampler.at(o + x_near * u));
          for (int i = 0; i < segments && acc.a < settings.termination_opacity; ++i) {
            const double xa = x_near + i * d;
            const double xb = std::min(xa + d, x_far);
            const double s_b = normalised(sampler.at(o + xb * u));
            if (scale_invariant) {
              composite_segment(acc, eff, isos, s_f, s_b, true);
            } else {
              const double a = std::clamp(s_f, 0.0, 1.0), b = std::clamp(s_b, 0.0, 1.0);
              composite(acc, detail::reference_standard_entry(eff, a, b, xb - xa, steps_for(b - a)));
            }
            s_f = s_b;
          }
        } else {
          double s_prev = isos.empty() ? 0.0 : normalised(sampler.at(o + x_near * u));
          for (int i = 0; i < segments && acc.a < settings.termination_opacity; ++i) {
            const double xa = x_near + i * d;
            const double len = std::min(xa + d, x_far) - xa;
            const Sample s = sampler.at(o + (xa + 0.5 * len) * u);
            const double t = normalised(s);
            if (!isos.empty()) {
              composite_segment(acc, eff, isos, s_prev, t, false);
              s_prev = t;
            }
            const double tau = eff.attenuation(t);
            // Scale-invariant: attenuation per unit of the normalised data
            // value, times |d t / d xi| (K 8-11); standard: per unit length.
            const double depth = scale_invariant
                                     ? tau * std::abs(glm::dot(s.grad_world, u)) * scale * len
                                     : tau * len;
            const double alpha = 1.0 - std::exp(-depth);
            composite(acc, eff.color(t) * alpha, alpha);
          }
          if (!isos.empty() && acc.a < settings.termination_opacity) {
            composite_segment(acc, eff, isos, s_prev, normalised(sampler.at(o + x_far * u)), false);
          }
        }
      }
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
