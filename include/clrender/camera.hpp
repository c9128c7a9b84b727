#pragma once
/// \file camera.hpp
/// Orbit and explicit cameras, and the ray frame both renderers share.

#include <glm/vec3.hpp>

namespace clrender {

enum class Projection { Perspective, Orthographic };

/// An orbit camera looks at the centre of the volume's bounding sphere.
/// Azimuth 0 and elevation 0 look down -z with +y up and +x to the right;
/// azimuth turns about the up axis, elevation lifts the eye towards +y.
/// Perspective: vertical field of view `fov_deg` at distance
/// radius / sin(fov/2) (the bounding sphere just fits). Orthographic: a view
/// height of the sphere's diameter. `zoom` divides the view extent in both.
/// With `explicit_eye`, `eye`, `look_at` and `up` (world units) are used
/// instead of the orbit; framing (fov, ortho height) is unchanged.
struct Camera {
  Projection projection = Projection::Perspective;
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  double zoom = 1.0;
  double fov_deg = 30.0;
  bool explicit_eye = false;
  glm::dvec3 eye{0.0, 0.0, 1.0};
  glm::dvec3 look_at{0.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};

  void validate() const;  ///< throws InputError on zoom <= 0, fov outside (0, 180), ...
};

/// Everything needed to generate the ray through a pixel. Pixel (px, py) has
/// centre u = (2 (px + 0.5) / width - 1), v = (1 - 2 (py + 0.5) / height)
/// (row 0 at the top). Perspective: origin = eye, direction =
/// normalize(forward + u * right + v * up). Orthographic: origin = eye +
/// u * right + v * up, direction = forward. `right` and `up` carry the
/// half-extents of the image plane (at distance 1 for perspective).
struct RayFrame {
  Projection projection;
  glm::dvec3 eye, forward, right, up;

  /// The ray through pixel (px, py) of a width x height image.
  void ray(int px, int py, int width, int height, glm::dvec3& origin, glm::dvec3& direction) const;
};

/// The frame of `camera` for a volume with box [box_min, box_max] and an
/// image of the given aspect ratio (width / height).
RayFrame make_ray_frame(const Camera& camera, glm::dvec3 box_min, glm::dvec3 box_max,
                        double aspect);

}  // namespace clrender
