#include <gtest/gtest.h>

#include <clrender/camera.hpp>
#include <clrender/error.hpp>
#include <cmath>
#include <glm/geometric.hpp>

using namespace clrender;

namespace {
void expect_vec_near(glm::dvec3 a, glm::dvec3 b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}
}  // namespace

TEST(Camera, DefaultOrbitLooksDownMinusZWithYUp) {
  Camera c;
  const RayFrame f = make_ray_frame(c, glm::dvec3(-1), glm::dvec3(1), 1.0);
  expect_vec_near(f.forward, {0, 0, -1}, 1e-12);
  expect_vec_near(glm::normalize(f.up), {0, 1, 0}, 1e-12);
  expect_vec_near(glm::normalize(f.right), {1, 0, 0}, 1e-12);
  // Distance radius / sin(fov / 2) with radius sqrt(3).
  EXPECT_NEAR(glm::length(f.eye), std::sqrt(3.0) / std::sin(15.0 * M_PI / 180.0), 1e-9);
}

TEST(Camera, BoundingSphereJustFitsTheVerticalFieldOfView) {
  Camera c;
  c.fov_deg = 40.0;
  c.azimuth_deg = 33.0;
  c.elevation_deg = -21.0;
  const glm::dvec3 lo(-2, -1, 0), hi(4, 1, 3);
  const RayFrame f = make_ray_frame(c, lo, hi, 1.0);
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double radius = 0.5 * glm::length(hi - lo);
  // The ray through the top edge of the image is tangent to the sphere.
  const glm::dvec3 top = glm::normalize(f.forward + f.up);
  const glm::dvec3 to_c = centre - f.eye;
  const double dist_to_line = glm::length(to_c - glm::dot(to_c, top) * top);
  EXPECT_NEAR(dist_to_line, radius, 1e-9);
  EXPECT_NEAR(glm::dot(f.forward, glm::normalize(to_c)), 1.0, 1e-12);
}

TEST(Camera, FrameIsOrthonormalAtThePoles) {
  for (double el : {-90.0, 90.0}) {
    Camera c;
    c.elevation_deg = el;
    c.azimuth_deg = 10.0;
    const RayFrame f = make_ray_frame(c, glm::dvec3(-1), glm::dvec3(1), 2.0);
    EXPECT_NEAR(glm::dot(f.forward, f.up), 0.0, 1e-12);
    EXPECT_NEAR(glm::dot(f.forward, f.right), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(f.right) / glm::length(f.up), 2.0, 1e-12);  // aspect
  }
}

TEST(Camera, OrthographicViewHeightIsTheSphereDiameterOverZoom) {
  Camera c;
  c.projection = Projection::Orthographic;
  c.zoom = 2.0;
  const RayFrame f = make_ray_frame(c, glm::dvec3(-1), glm::dvec3(1), 1.0);
  EXPECT_NEAR(glm::length(f.up), std::sqrt(3.0) / 2.0, 1e-12);
  glm::dvec3 o, d;
  f.ray(0, 0, 4, 4, o, d);
  expect_vec_near(d, f.forward, 0.0);
}

TEST(Camera, FramingScalesWithTheVolume) {
  // What makes scale invariance testable: scale the box by k and the eye
  // scales by k while ray directions stay.
  Camera c;
  c.azimuth_deg = 30.0;
  c.elevation_deg = 20.0;
  const RayFrame a = make_ray_frame(c, glm::dvec3(-1, -2, 0), glm::dvec3(1, 2, 3), 1.5);
  const RayFrame b = make_ray_frame(c, glm::dvec3(-10, -20, 0), glm::dvec3(10, 20, 30), 1.5);
  expect_vec_near(b.eye, 10.0 * a.eye, 1e-9);
  glm::dvec3 oa, da, ob, db;
  a.ray(3, 7, 16, 16, oa, da);
  b.ray(3, 7, 16, 16, ob, db);
  expect_vec_near(da, db, 1e-12);
}

TEST(Camera, ExplicitEyeLooksAtTheTarget) {
  Camera c;
  c.explicit_eye = true;
  c.eye = {5, 0, 0};
  c.look_at = {0, 0, 0};
  c.up = {0, 0, 1};
  const RayFrame f = make_ray_frame(c, glm::dvec3(-1), glm::dvec3(1), 1.0);
  expect_vec_near(f.forward, {-1, 0, 0}, 1e-12);
  expect_vec_near(glm::normalize(f.up), {0, 0, 1}, 1e-12);
  glm::dvec3 o, d;
  f.ray(1, 1, 3, 3, o, d);  // the centre pixel
  expect_vec_near(d, {-1, 0, 0}, 1e-12);
}

TEST(Camera, RejectsBadValues) {
  Camera c;
  c.zoom = 0.0;
  EXPECT_THROW(c.validate(), InputError);
  c = Camera{};
  c.fov_deg = 180.0;
  EXPECT_THROW(c.validate(), InputError);
  c = Camera{};
  c.explicit_eye = true;
  c.eye = c.look_at = {1, 1, 1};
  EXPECT_THROW(c.validate(), InputError);
  c.look_at = {0, 0, 0};
  c.up = {1, 1, 1};  // parallel to the view direction
  EXPECT_THROW(c.validate(), InputError);
}
