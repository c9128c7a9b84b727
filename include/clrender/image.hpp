#pragma once
/// \file image.hpp
/// Linear, premultiplied RGBA float images.

#include <cstddef>
#include <glm/vec4.hpp>
#include <vector>

namespace clrender {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;  ///< width * height * 4, row 0 at the top
  /// Blend modes max, min, average: the data value per pixel (width *
  /// height, row 0 at the top), NaN where the ray misses the volume; empty
  /// for composite.
  std::vector<float> value;
  /// Camera-space depth per pixel (width * height, row 0 at the top): the
  /// distance from the eye along the viewing direction, world units, of the
  /// first point where the ray's accumulated opacity reaches
  /// RenderSettings::depth_threshold (blend max and min: of the extreme;
  /// average: of the ray's entry); +inf where there is none. Empty when a
  /// renderer does not compute it.
  std::vector<float> depth;

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(std::size_t(w) * h * 4, 0.0f) {}

  glm::vec4 at(int x, int y) const {
    const float* p = &rgba[(std::size_t(y) * width + x) * 4];
    return {p[0], p[1], p[2], p[3]};
  }
};

}  // namespace clrender
