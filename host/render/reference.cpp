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

  Image image(settings.width, settings.height);
  for (int py = 0; py < settings.height; ++py) {
    for (int px = 0; px < settings.width; ++px) {
      glm::dvec3 o, u;
      frame.ray(px, py, settings.width, settings.height, o, u);
      double x_near, x_far;
      glm::dvec3 colour(0.0);
      double alpha_acc = 0.0;
      if (clip(o, u, volume.box_min(), volume.box_max(), x_near, x_far)) {
        const int segments = int(std::ceil((x_far - x_near) / d));
        for (int i = 0; i < segments; ++i) {
          const double xa = x_near + i * d;
          const double len = std::min(xa + d, x_far) - xa;
          const Sample s = sampler.at(o + (xa + 0.5 * len) * u);
          const double t = (s.value - lo) * scale;
          const double tau = tf.attenuation(t);
          // Scale-invariant: attenuation per unit of the normalised data
          // value, times |d t / d xi| (K 8-11); standard: per unit length.
          const double depth =
              scale_invariant ? tau * std::abs(glm::dot(s.grad_world, u)) * scale * len : tau * len;
          const double alpha = 1.0 - std::exp(-depth);
          colour += (1.0 - alpha_acc) * alpha * tf.color(t);
          alpha_acc += (1.0 - alpha_acc) * alpha;
          if (alpha_acc >= settings.termination_opacity) break;
        }
      }
      float* p = &image.rgba[(std::size_t(py) * settings.width + px) * 4];
      p[0] = float(colour.r);
      p[1] = float(colour.g);
      p[2] = float(colour.b);
      p[3] = float(alpha_acc);
    }
  }
  return image;
}

}  // namespace clrender
