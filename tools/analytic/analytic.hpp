#pragma once
// Closed-form answers for simple scenes, written without the renderer's code.
#include <algorithm>
#include <clrender/camera.hpp>
#include <cmath>
#include <glm/vec3.hpp>
#include <limits>

namespace clrender::test {

/// Entry and exit distance of the ray o + x u (x >= 0) through the box.
inline bool ray_box(glm::dvec3 o, glm::dvec3 u, glm::dvec3 lo, glm::dvec3 hi, double& x0,
                    double& x1) {
  x0 = 0.0;
  x1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(u[a]) < 1e-300) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    const double t0 = (lo[a] - o[a]) / u[a], t1 = (hi[a] - o[a]) / u[a];
    x0 = std::max(x0, std::min(t0, t1));
    x1 = std::min(x1, std::max(t0, t1));
  }
  return x1 > x0;
}

/// Total variation of f along the ray between x0 and x1, by fine sampling.
template <typename F>
double total_variation(F f, glm::dvec3 o, glm::dvec3 u, double x0, double x1, int steps) {
  double v = 0.0, prev = f(o + x0 * u);
  for (int i = 1; i <= steps; ++i) {
    const double s = f(o + (x0 + (x1 - x0) * i / steps) * u);
    v += std::abs(s - prev);
    prev = s;
  }
  return v;
}

}  // namespace clrender::test
