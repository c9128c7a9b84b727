// An oracle for the scheme itself (issue 14): the volume-rendering integral
// of a closed-form field along each ray, solved as an ODE in double
// precision with steps a thousand times finer than the renderer's and
// nothing of its segment scheme (no segments, no tables, no sample
// positions in common), and the renderer's error against it as the step
// shrinks. The reference renderer (host/render/reference.cpp) copies the
// kernels' discretisation, so it cannot see a flaw of the scheme; this can.
//
// Along a ray o + xi u through the box, with t the value normalised to the
// transfer function's domain, sigma(xi) the extinction per world unit
// (standard: tau(t); scale-invariant: tau(t) |dt/dxi|, K 8-11):
//   T' = sigma,   C' = c(t) sigma e^-T,   alpha = 1 - e^-T.
// Classical RK4 on [x0, x1] in 4000 steps; |dt/dxi| has kinks where the ray
// is tangent to an isosurface, where RK4 drops to second order locally,
// still below 1e-6 here.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>

#include "analytic.hpp"
#include "device_fixture.hpp"

using namespace clrender;

namespace {

glm::dvec4 continuous_integral(const ProceduralField& field, const TransferFunction& tf, double lo,
                               double hi, Integral integral, glm::dvec3 o, glm::dvec3 u, double x0,
                               double x1) {
  const double scale = 1.0 / (hi - lo);
  // d/dxi of (T, C.r, C.g, C.b) at xi, given T.
  const auto f = [&](double xi, double T) {
    const glm::dvec3 p = o + xi * u;  // world = native for Volume::from_field
    const double t = std::clamp((field.value(p) - lo) * scale, 0.0, 1.0);
    const double along = std::abs(glm::dot(field.gradient(p), u)) * scale;
    const double sigma = tf.attenuation(t) * (integral == Integral::ScaleInvariant ? along : 1.0);
    return glm::dvec4(sigma, tf.color(t) * sigma * std::exp(-T));
  };
  const int n = 4000;
  const double h = (x1 - x0) / n;
  glm::dvec4 y(0.0);  // (T, C)
  for (int i = 0; i < n; ++i) {
    const double xi = x0 + i * h;
    const glm::dvec4 k1 = f(xi, y.x);
    const glm::dvec4 k2 = f(xi + 0.5 * h, y.x + 0.5 * h * k1.x);
    const glm::dvec4 k3 = f(xi + 0.5 * h, y.x + 0.5 * h * k2.x);
    const glm::dvec4 k4 = f(xi + h, y.x + h * k3.x);
    y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return {y.y, y.z, y.w, 1.0 - std::exp(-y.x)};
}

struct Errors {
  double mean = 0.0, max = 0.0;
};

}  // namespace

// Marschner-Lobb evaluated in closed form by the kernel, a smooth transfer
// function, an oblique perspective view; steps 2, 1, 0.5, 0.25 voxels of
// 48^3. The mean error over the pixels halves about fourfold per halving
// of the step (second order) for both classifications and both integrals:
// post-classification is the midpoint rule; pre-integration is exact where
// s is linear on a segment and errs with its curvature. The measured orders
// and errors are printed (docs/testing.md quotes them); the test holds the
// orders from step 1 down to >= 1.6 (measured 1.82 to 2.21) and the finest
// mean error below 2e-3 (measured 1.3e-5 to 2.1e-4).
TEST(Convergence, SecondOrderTowardsTheContinuousIntegral) {
  const ProceduralField field{FieldKind::MarschnerLobb};
  const Volume volume = Volume::from_field(field, 48);
  const TransferFunction tf({{0.0, {0.2, 0.3, 0.9}}, {0.5, {0.9, 0.8, 0.3}}, {1.0, {0.9, 0.2, 0.1}}},
                            {{0.0, 0.0}, {0.3, 0.5}, {0.6, 3.0}, {1.0, 1.0}});
  const auto [lo, hi] = tf.domain_or(volume.value_min(), volume.value_max());
  Camera camera;
  camera.azimuth_deg = 24.0;
  camera.elevation_deg = 31.0;
  RenderSettings settings;
  settings.width = settings.height = 16;
  settings.field_evaluation = FieldEvaluation::Analytic;
  settings.termination_opacity = 1.0;
  settings.table_size = 4096;
  RenderTuning tuning;
  tuning.tf_table_size = 65536;
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(), 1.0);

  for (Integral integral : {Integral::ScaleInvariant, Integral::Standard}) {
    // The oracle once per integral.
    std::vector<glm::dvec4> exact(std::size_t(settings.width) * settings.height, glm::dvec4(0.0));
    int hits = 0;
    for (int y = 0; y < settings.height; ++y) {
      for (int x = 0; x < settings.width; ++x) {
        glm::dvec3 o, u;
        frame.ray(x, y, settings.width, settings.height, o, u);
        double x0, x1;
        if (!test::ray_box(o, u, volume.box_min(), volume.box_max(), x0, x1)) continue;
        exact[std::size_t(y) * settings.width + x] =
            continuous_integral(field, tf, lo, hi, integral, o, u, x0, x1);
        ++hits;
      }
    }
    ASSERT_GT(hits, 120);
    for (Classification c : {Classification::Post, Classification::Preintegrated}) {
      // The standard 3D table costs n^2 depth integrations per step.
      settings.table_size = integral == Integral::ScaleInvariant ? 4096 : 512;
      settings.integral = integral;
      settings.classification = c;
      Renderer renderer = test::make_renderer(volume, tf);
      std::vector<Errors> errors;
      const std::vector<double> steps = {2.0, 1.0, 0.5, 0.25};
      for (double step : steps) {
        settings.step_voxels = step;
        const Image img = renderer.render(camera, settings, tuning);
        Errors e;
        for (std::size_t i = 0; i < exact.size(); ++i) {
          for (int k = 0; k < 4; ++k) {
            const double d = std::abs(double(img.rgba[4 * i + k]) - exact[i][k]);
            e.mean += d / double(exact.size() * 4);
            e.max = std::max(e.max, d);
          }
        }
        errors.push_back(e);
      }
      std::string line = std::string(to_string(integral)) + " " + to_string(c) + ":";
      for (std::size_t i = 0; i < steps.size(); ++i) {
        char buf[96];
        std::snprintf(buf, sizeof buf, " step %.2f mean %.2e max %.2e", steps[i], errors[i].mean,
                      errors[i].max);
        line += buf;
        if (i > 0) {
          const double order = std::log2(errors[i - 1].mean / errors[i].mean);
          std::snprintf(buf, sizeof buf, " (order %.2f)", order);
          line += buf;
          // From step 1 on (2 -> 1 is pre-asymptotic for the standard 3D
          // table: order 1.3 measured).
          if (i >= 2) EXPECT_GT(order, 1.6) << line;
        }
      }
      std::printf("%s\n", line.c_str());
      RecordProperty(std::string(to_string(integral)) + "_" + to_string(c), line);
      EXPECT_LT(errors.back().mean, 2e-3) << line;
    }
  }
}
