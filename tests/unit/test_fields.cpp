// The procedural fields are the analytic truth of the test ladder, so their
// gradients are checked against central differences of their values.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/field.hpp>
#include <clrender/volume.hpp>
#include <cmath>
#include <glm/geometric.hpp>
#include <random>

using namespace clrender;

class FieldGradient : public ::testing::TestWithParam<FieldKind> {};

TEST_P(FieldGradient, MatchesCentralDifferencesOfValues) {
  const ProceduralField f{GetParam()};
  std::mt19937 rng(42);
  const glm::dvec3 lo = f.domain_lo(), hi = f.domain_hi();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 200; ++n) {
    const glm::dvec3 p = lo + glm::dvec3(u(rng), u(rng), u(rng)) * (hi - lo);
    const double h = 1e-6 * (hi.x - lo.x);
    glm::dvec3 fd;
    for (int a = 0; a < 3; ++a) {
      glm::dvec3 e(0.0);
      e[a] = h;
      fd[a] = (f.value(p + e) - f.value(p - e)) / (2.0 * h);
    }
    const glm::dvec3 g = f.gradient(p);
    const double scale = std::max(1.0, glm::length(fd));
    EXPECT_NEAR(glm::length(g - fd) / scale, 0.0, 1e-5)
        << f.name() << " at (" << p.x << ", " << p.y << ", " << p.z << ")";
  }
}

INSTANTIATE_TEST_SUITE_P(AllFields, FieldGradient,
                         ::testing::Values(FieldKind::Coulomb, FieldKind::MarschnerLobb,
                                           FieldKind::Hydrogen, FieldKind::Sphere,
                                           FieldKind::Ramp));

TEST(Fields, SphereIsosurfacesAreEccentricSpheres) {
  const ProceduralField f{FieldKind::Sphere};
  // Isosurface v is the sphere of radius v centred at (v/2, 0, 0).
  for (double v : {0.1, 0.3, 0.5, 0.8}) {
    for (double theta : {0.0, 0.7, 1.6, 2.5, 3.14159}) {
      for (double phi : {0.0, 1.0, 2.0, 4.0}) {
        const glm::dvec3 dir(std::cos(theta), std::sin(theta) * std::cos(phi),
                             std::sin(theta) * std::sin(phi));
        EXPECT_NEAR(f.value(glm::dvec3(v / 2, 0, 0) + v * dir), v, 1e-12);
      }
    }
  }
  // The gradient magnitude varies threefold over one isosurface.
  EXPECT_NEAR(glm::length(f.gradient({0.75, 0, 0})), 1.0 / 1.5, 1e-12);
  EXPECT_NEAR(glm::length(f.gradient({-0.25, 0, 0})), 2.0, 1e-12);
}

TEST(Fields, MarschnerLobbKnownValues) {
  const ProceduralField f{FieldKind::MarschnerLobb};
  // At the origin: (1 - 0 + a (1 + cos(2 pi 6))) / (2 (1 + a)) = (1 + 2a) / (2 + 2a).
  EXPECT_NEAR(f.value({0, 0, 0}), 1.5 / 2.5, 1e-12);
  // At z = 1, r = 1: (1 - 1 + a (1 + cos(0))) / (2.5) = 0.5 / 2.5.
  EXPECT_NEAR(f.value({1, 0, 1}), 0.2, 1e-12);
}

TEST(Fields, HydrogenIsNormalisedToOneAtItsMaximum) {
  const ProceduralField f{FieldKind::Hydrogen};
  EXPECT_NEAR(f.value({0, 0, 6}), 1.0, 1e-12);
  EXPECT_NEAR(f.value({0, 0, -6}), 1.0, 1e-12);
  EXPECT_LT(f.value({0, 0, 5.5}), 1.0);
  // The nodal cone 3 cos^2(theta) = 1 has zero density.
  const double theta = std::acos(1.0 / std::sqrt(3.0));
  EXPECT_NEAR(f.value({5 * std::sin(theta), 0, 5 * std::cos(theta)}), 0.0, 1e-12);
}

TEST(Fields, CoulombCopiesAreScaledReplicas) {
  const ProceduralField f{FieldKind::Coulomb};
  // Near each charge the field is dominated by it; a copy scaled by lambda
  // reaches the same value at lambda times the distance.
  const double far_main = f.value({-0.35 + 0.02, -0.2, 0.0});
  const double far_half = f.value({0.45 + 0.01, -0.3, 0.0});
  EXPECT_NEAR(far_main, far_half, 0.05 * far_main);
}

TEST(Fields, UnknownNameIsRejectedWithTheChoices) {
  try {
    ProceduralField::from_name("teapot");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("teapot"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("marschner-lobb"), std::string::npos);
  }
}

TEST(Fields, SampledGridSpansTheDomain) {
  const Volume v = Volume::from_field(ProceduralField{FieldKind::Ramp}, 9);
  EXPECT_EQ(v.dims(), glm::ivec3(9));
  EXPECT_DOUBLE_EQ(v.box_min().x, -1.0);
  EXPECT_DOUBLE_EQ(v.box_max().x, 1.0);
  EXPECT_DOUBLE_EQ(v.value_min(), 0.0);
  EXPECT_DOUBLE_EQ(v.value_max(), 1.0);
  EXPECT_NEAR(v.voxel(2, 5, 7), 0.25, 1e-7);
  ASSERT_TRUE(v.field().has_value());
  EXPECT_EQ(v.field()->kind, FieldKind::Ramp);
}
