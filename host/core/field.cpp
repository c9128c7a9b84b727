// Closed-form procedural fields in double precision (docs/theory.md §12). The kernels
// carry their own single-precision copy in kernels/fields.clh; tests compare
// the two, so a change here must be made there too.
#include <clrender/error.hpp>
#include <clrender/field.hpp>
#include <cmath>
#include <glm/geometric.hpp>

namespace clrender {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Coulomb: one unit charge and two copies of it scaled down in space by
// lambda (so with charge lambda); softened by eps*lambda, which keeps each
// copy an exact scaled replica of the first.
struct Charge {
  glm::dvec3 p;
  double lambda;
};
constexpr double kCoulombEps = 0.05;
const Charge kCharges[3] = {
    {{-0.35, -0.2, 0.0}, 1.0}, {{0.45, -0.3, 0.0}, 0.5}, {{0.3, 0.45, 0.0}, 0.25}};

// Marschner–Lobb parameters.
constexpr double kMlFm = 6.0;
constexpr double kMlA = 0.25;

// Hydrogen 3d_z^2 density e^(-2r/3) (3z^2 - r^2)^2, divided by its maximum
// 4 * 6^4 * e^-4 (on the z axis at r = 6).
const double kHydrogenNorm = 4.0 * 1296.0 * std::exp(-4.0);
constexpr double kHydrogenExtent = 20.0;

// Eccentric spheres: isosurface v is the sphere |p - v*delta*e_x| = v.
constexpr double kSphereDelta = 0.5;

}  // namespace

glm::dvec3 ProceduralField::domain_lo() const {
  return kind == FieldKind::Hydrogen ? glm::dvec3(-kHydrogenExtent) : glm::dvec3(-1.0);
}

glm::dvec3 ProceduralField::domain_hi() const { return -domain_lo(); }

double ProceduralField::value(glm::dvec3 p) const {
  switch (kind) {
    case FieldKind::Coulomb: {
      double s = 0.0;
      for (const Charge& c : kCharges) {
        glm::dvec3 d = p - c.p;
        double e = kCoulombEps * c.lambda;
        s += c.lambda / std::sqrt(glm::dot(d, d) + e * e);
      }
      return s;
    }
    case FieldKind::MarschnerLobb: {
      double r = std::sqrt(p.x * p.x + p.y * p.y);
      double rho_r = std::cos(2.0 * kPi * kMlFm * std::cos(kPi * r / 2.0));
      return (1.0 - std::sin(kPi * p.z / 2.0) + kMlA * (1.0 + rho_r)) / (2.0 * (1.0 + kMlA));
    }
    case FieldKind::Hydrogen: {
      double r = glm::length(p);
      double q = 2.0 * p.z * p.z - p.x * p.x - p.y * p.y;
      return std::exp(-2.0 * r / 3.0) * q * q / kHydrogenNorm;
    }
    case FieldKind::Sphere: {
      const double dl = kSphereDelta, k = 1.0 - dl * dl;
      double d = std::sqrt(dl * dl * p.x * p.x + k * glm::dot(p, p));
      return (d - dl * p.x) / k;
    }
    case FieldKind::Ramp:
      return 0.5 * (p.x + 1.0);
  }
  return 0.0;
}

glm::dvec3 ProceduralField::gradient(glm::dvec3 p) const {
  switch (kind) {
    case FieldKind::Coulomb: {
      glm::dvec3 g(0.0);
      for (const Charge& c : kCharges) {
        glm::dvec3 d = p - c.p;
        double e = kCoulombEps * c.lambda;
        double r2 = glm::dot(d, d) + e * e;
        g -= c.lambda * d / (r2 * std::sqrt(r2));
      }
      return g;
    }
    case FieldKind::MarschnerLobb: {
      const double norm = 1.0 / (2.0 * (1.0 + kMlA));
      double r = std::sqrt(p.x * p.x + p.y * p.y);
      double gz = -(kPi / 2.0) * std::cos(kPi * p.z / 2.0) * norm;
      if (r < 1e-12) return {0.0, 0.0, gz};
      double drho_dr = std::sin(2.0 * kPi * kMlFm * std::cos(kPi * r / 2.0)) * 2.0 * kPi * kMlFm *
                       std::sin(kPi * r / 2.0) * (kPi / 2.0);
      double gr = kMlA * drho_dr * norm / r;
      return {gr * p.x, gr * p.y, gz};
    }
    case FieldKind::Hydrogen: {
      double r = glm::length(p);
      double q = 2.0 * p.z * p.z - p.x * p.x - p.y * p.y;
      double e = std::exp(-2.0 * r / 3.0);
      glm::dvec3 grad_q(-2.0 * p.x, -2.0 * p.y, 4.0 * p.z);
      glm::dvec3 grad_e = r > 1e-12 ? (-2.0 / 3.0) * e * p / r : glm::dvec3(0.0);
      return (q * q * grad_e + 2.0 * e * q * grad_q) / kHydrogenNorm;
    }
    case FieldKind::Sphere: {
      const double dl = kSphereDelta, k = 1.0 - dl * dl;
      double d = std::sqrt(dl * dl * p.x * p.x + k * glm::dot(p, p));
      if (d < 1e-12) return glm::dvec3(0.0);
      return {(p.x / d - dl) / k, p.y / d, p.z / d};
    }
    case FieldKind::Ramp:
      return {0.5, 0.0, 0.0};
  }
  return glm::dvec3(0.0);
}

const char* ProceduralField::name() const {
  switch (kind) {
    case FieldKind::Coulomb:
      return "coulomb";
    case FieldKind::MarschnerLobb:
      return "marschner-lobb";
    case FieldKind::Hydrogen:
      return "hydrogen";
    case FieldKind::Sphere:
      return "sphere";
    case FieldKind::Ramp:
      return "ramp";
  }
  return "?";
}

std::vector<CoulombCharge> coulomb_charges() {
  std::vector<CoulombCharge> out;
  for (const Charge& c : kCharges) out.push_back({c.p, c.lambda});
  return out;
}

std::vector<std::string> ProceduralField::names() {
  return {"coulomb", "marschner-lobb", "hydrogen", "sphere", "ramp"};
}

ProceduralField ProceduralField::from_name(const std::string& name) {
  for (FieldKind k : {FieldKind::Coulomb, FieldKind::MarschnerLobb, FieldKind::Hydrogen,
                      FieldKind::Sphere, FieldKind::Ramp}) {
    if (name == ProceduralField{k}.name()) return {k};
  }
  std::string all;
  for (const auto& n : names()) all += (all.empty() ? "" : ", ") + n;
  throw InputError("unknown built-in field '" + name + "' (choose one of: " + all + ")");
}

}  // namespace clrender
