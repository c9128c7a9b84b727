#pragma once
/// \file field.hpp
/// Built-in procedural scalar fields with closed-form values and gradients
/// (docs/theory.md §12). They are the analytic truth the tests hold the renderer to.

#include <glm/vec3.hpp>
#include <string>
#include <vector>

namespace clrender {

enum class FieldKind {
  Coulomb,        ///< three Coulomb potentials, two scaled-down copies of the third
  MarschnerLobb,  ///< Marschner–Lobb test signal, isovalue 0.5
  Hydrogen,       ///< |psi|^2 of the hydrogen 3d_z^2 orbital, normalised to max 1
  Sphere,         ///< nested eccentric spheres: isosurface v is the sphere of
                  ///< radius v centred at (v/2, 0, 0); |grad s| varies 3x over it
  Ramp,           ///< s = (x + 1) / 2, linear
};

/// A procedural field on its native domain box [lo, hi].
struct ProceduralField {
  FieldKind kind;

  /// The field's native domain (the box it is sampled or rendered over).
  glm::dvec3 domain_lo() const;
  glm::dvec3 domain_hi() const;

  /// Value and gradient at a point of the native domain.
  double value(glm::dvec3 p) const;
  glm::dvec3 gradient(glm::dvec3 p) const;

  /// Parses "coulomb", "marschner-lobb", "hydrogen", "sphere", "ramp".
  static ProceduralField from_name(const std::string& name);
  const char* name() const;
  static std::vector<std::string> names();
};

/// One charge of the Coulomb field: centre (native domain) and the scale
/// lambda of the copy (charge lambda, softening proportional to lambda).
struct CoulombCharge {
  glm::dvec3 centre;
  double scale;
};

/// The Coulomb field's charges: the original (scale 1) and its two copies
/// scaled down in space.
std::vector<CoulombCharge> coulomb_charges();

}  // namespace clrender
