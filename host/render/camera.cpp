#include <clrender/camera.hpp>
#include <clrender/error.hpp>
#include <cmath>
#include <glm/geometric.hpp>

namespace clrender {
namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
}  // namespace

void Camera::validate() const {
  if (!(std::isfinite(zoom) && zoom > 0.0)) throw InputError("camera: zoom must be > 0");
  if (!(std::isfinite(fov_deg) && fov_deg > 0.0 && fov_deg < 180.0)) {
    throw InputError("camera: fov must be in (0, 180) degrees");
  }
  if (!std::isfinite(azimuth_deg) || !std::isfinite(elevation_deg)) {
    throw InputError("camera: azimuth and elevation must be finite");
  }
  if (explicit_eye) {
    if (!finite3(eye) || !finite3(look_at) || !finite3(up)) {
      throw InputError("camera: eye, look-at and up must be finite");
    }
    glm::dvec3 f = look_at - eye;
    if (glm::length(f) == 0.0) throw InputError("camera: eye and look-at coincide");
    if (glm::length(glm::cross(f, up)) <= 1e-12 * glm::length(f) * glm::length(up)) {
      throw InputError("camera: up is parallel to the view direction (or zero)");
    }
  }
}

void RayFrame::ray(int px, int py, int width, int height, glm::dvec3& origin,
                   glm::dvec3& direction) const {
  const double u = 2.0 * (px + 0.5) / width - 1.0;
  const double v = 1.0 - 2.0 * (py + 0.5) / height;
  if (projection == Projection::Perspective) {
    origin = eye;
    direction = glm::normalize(forward + u * right + v * up);
  } else {
    origin = eye + u * right + v * up;
    direction = forward;
  }
}

RayFrame make_ray_frame(const Camera& camera, glm::dvec3 box_min, glm::dvec3 box_max,
                        double aspect) {
  camera.validate();
  const glm::dvec3 centre = 0.5 * (box_min + box_max);
  const double radius = 0.5 * glm::length(box_max - box_min);
  const double half_fov = 0.5 * camera.fov_deg * kDegToRad;

  glm::dvec3 forward, up_dir;
  glm::dvec3 eye;
  if (camera.explicit_eye) {
    eye = camera.eye;
    forward = glm::normalize(camera.look_at - camera.eye);
    glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
    up_dir = glm::cross(right, forward);
  } else {
    const double az = camera.azimuth_deg * kDegToRad, el = camera.elevation_deg * kDegToRad;
    const glm::dvec3 to_eye(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
    // d(to_eye)/d(el): never parallel to to_eye, so the frame has no pole.
    up_dir = glm::dvec3(-std::sin(az) * std::sin(el), std::cos(el), -std::cos(az) * std::sin(el));
    forward = -to_eye;
    const double distance = camera.projection == Projection::Perspective
                                ? radius / std::sin(half_fov)
                                : 2.0 * radius + 1e-9;  // outside the sphere
    eye = centre + distance * to_eye;
  }
  const glm::dvec3 right_dir = glm::cross(forward, up_dir);

  double half_h;
  if (camera.projection == Projection::Perspective) {
    half_h = std::tan(half_fov) / camera.zoom;
  } else {
    half_h = radius / camera.zoom;
  }
  RayFrame f;
  f.projection = camera.projection;
  f.eye = eye;
  f.forward = forward;
  f.right = right_dir * (half_h * aspect);
  f.up = up_dir * half_h;
  return f;
}

}  // namespace clrender
