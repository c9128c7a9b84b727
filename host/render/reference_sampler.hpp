#pragma once
// Double-precision sampling of a volume for the CPU paths (the reference
// renderer and slice views): trilinear reconstruction and its exact
// derivative, or the closed-form field.
#include <algorithm>
#include <clrender/volume.hpp>
#include <cmath>
#include <glm/vec3.hpp>

namespace clrender::detail {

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
    double corner[8];
    glm::dvec3 grad_idx(0.0);
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
      const double s = v_.voxel(i0.x + dx, i0.y + dy, i0.z + dz);
      corner[c] = s;
      const double wx = dx ? t.x : 1.0 - t.x, wy = dy ? t.y : 1.0 - t.y, wz = dz ? t.z : 1.0 - t.z;
      grad_idx.x += s * (dx ? 1.0 : -1.0) * wy * wz;
      grad_idx.y += s * wx * (dy ? 1.0 : -1.0) * wz;
      grad_idx.z += s * wx * wy * (dz ? 1.0 : -1.0);
    }
    // Nested lerps a + t (b - a): exact where the corners are equal, so a
    // constant region holds its value exactly (a sum of weighted corners
    // jitters by an ulp, which on a plateau at an isovalue made spurious
    // crossings).
    auto lerp = [](double a, double b, double f) { return a + f * (b - a); };
    const double x00 = lerp(corner[0], corner[1], t.x), x10 = lerp(corner[2], corner[3], t.x);
    const double x01 = lerp(corner[4], corner[5], t.x), x11 = lerp(corner[6], corner[7], t.x);
    const double value = lerp(lerp(x00, x10, t.y), lerp(x01, x11, t.y), t.z);
    return {value, grad_idx / v_.spacing()};
  }

 private:
  const Volume& v_;
  bool analytic_;
};

}  // namespace clrender::detail
