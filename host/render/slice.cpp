#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/slice.hpp>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "render/reference_sampler.hpp"

namespace clrender {

void SliceSettings::validate() const {
  if (axis < 0 || axis > 2) throw InputError("--slice: axis must be x, y or z");
  if (!(position >= 0.0 && position <= 1.0)) {
    throw InputError("--slice: position must be in [0, 1] (a fraction of the box)");
  }
  if (isolines < 1 || isolines > 1000) throw InputError("--isolines: must be in 1..1000");
  if (!(line_width > 0.0 && line_width < 100.0)) throw InputError("slice: line width out of range");
  if (width < 1 || height < 1 || width > 16384 || height > 16384) {
    throw InputError("slice: image size out of range");
  }
}

Image render_slice(const Volume& volume, const TransferFunction& tf, const SliceSettings& s) {
  s.validate();
  const bool analytic = s.field_evaluation == FieldEvaluation::Analytic;
  if (analytic && !volume.field()) {
    throw InputError("analytic field evaluation needs a built-in procedural volume");
  }
  const detail::ReferenceSampler sampler(volume, analytic);
  const glm::dvec3 lo = volume.box_min(), hi = volume.box_max();
  // In-plane axes: the two others, in order (x, y) for a z slice etc.
  const int ax = s.axis == 0 ? 1 : 0, ay = s.axis == 2 ? 1 : 2;
  const double extent_x = hi[ax] - lo[ax], extent_y = hi[ay] - lo[ay];
  // World units per pixel, fitting the slice into the image.
  const double scale = std::max(extent_x / s.width, extent_y / s.height);
  const glm::dvec2 centre(0.5 * (lo[ax] + hi[ax]), 0.5 * (lo[ay] + hi[ay]));
  const auto [vlo, vhi] = tf.domain_or(volume.value_min(), volume.value_max());
  const double spacing = (vhi - vlo) / (s.isolines + 1);

  Image img(s.width, s.height);
  for (int py = 0; py < s.height; ++py) {
    for (int px = 0; px < s.width; ++px) {
      glm::dvec3 p;
      p[s.axis] = lo[s.axis] + s.position * (hi[s.axis] - lo[s.axis]);
      p[ax] = centre.x + (px + 0.5 - 0.5 * s.width) * scale;
      p[ay] = centre.y - (py + 0.5 - 0.5 * s.height) * scale;
      float* out = &img.rgba[(std::size_t(py) * s.width + px) * 4];
      out[3] = 1.0f;
      if (p[ax] < lo[ax] || p[ax] > hi[ax] || p[ay] < lo[ay] || p[ay] > hi[ay]) continue;
      const detail::Sample smp = sampler.at(p);
      // Distance to the nearest isoline in pixels: value distance over the
      // in-plane gradient, which antialiases the lines.
      glm::dvec2 g(smp.grad_world[ax], smp.grad_world[ay]);
      const double g_px = glm::length(g) * scale;
      auto coverage = [&](double iso_value) {
        if (g_px <= 0.0) return smp.value == iso_value ? 1.0 : 0.0;
        const double d = std::abs(smp.value - iso_value) / g_px;
        return std::clamp(0.5 * s.line_width + 0.5 - d, 0.0, 1.0);
      };
      double line = 0.0;
      const double k = std::round((smp.value - vlo) / spacing);
      if (k >= 1 && k <= s.isolines) line = coverage(vlo + k * spacing);
      glm::dvec3 colour(1.0 - line);
      for (const Isosurface& iso : tf.isosurfaces()) {
        const double c = std::min(1.0, coverage(iso.value) * 1.5);
        colour = glm::mix(colour, iso.rgb, c);
      }
      out[0] = float(colour.r);
      out[1] = float(colour.g);
      out[2] = float(colour.b);
    }
  }
  return img;
}

}  // namespace clrender
