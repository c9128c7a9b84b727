#pragma once
/// \file transfer_function.hpp
/// Piecewise-linear transfer functions and isosurfaces.
///
/// Positions are normalised: 0 and 1 are the ends of the transfer-function
/// domain [lo, hi] in data units (by default the volume's value range).
/// Colour is non-associated linear RGB in [0, 1]. Attenuation is per unit of
/// the normalised domain for the scale-invariant integral (tau_d) and per unit
/// world length for the standard one (tau_p). Outside the first and last
/// control point both functions hold their end values.

#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace clrender {

struct ColorPoint {
  double x;        ///< normalised position in [0, 1]
  glm::dvec3 rgb;  ///< non-associated colour, each channel in [0, 1]
};

/// Largest attenuation a transfer function may hold. Anything above about
/// 1e9 is already opaque over the smallest step a float position resolves;
/// the bound keeps products with world lengths and colours far from float's
/// range in the tables and kernels (1e300 made NaN pixels).
constexpr double kMaxAttenuation = 1e12;

struct AttenuationPoint {
  double x;    ///< normalised position in [0, 1]
  double tau;  ///< attenuation, in [0, kMaxAttenuation]
};

/// An isosurface: a delta peak in tau_d of weight -ln(1 - opacity), so every
/// crossing contributes exactly `opacity` (docs/theory.md §6).
struct Isosurface {
  double value;    ///< isovalue in the volume's own data units
  double opacity;  ///< in [0, 1]; 1 is an opaque surface, 0 a no-op
  glm::dvec3 rgb;  ///< colour, each channel in [0, 1]
};

class TransferFunction {
 public:
  /// Validates: at least one point of each kind, positions finite, in [0, 1]
  /// and strictly increasing, attenuation finite and >= 0, colours in [0, 1],
  /// a domain (if given) with lo < hi, isosurface opacity in [0, 1].
  /// `source` names the file (or "built-in") in error messages.
  TransferFunction(std::vector<ColorPoint> colors, std::vector<AttenuationPoint> attenuation,
                   std::vector<Isosurface> isosurfaces = {},
                   std::optional<std::pair<double, double>> domain = std::nullopt,
                   const std::string& source = "transfer function");

  /// The default: a smooth ramp of attenuation over the upper part of the
  /// domain with a cool-to-warm colour map, so no non-constant volume
  /// renders blank.
  static TransferFunction default_for_volume();

  /// Constant colour and attenuation (docs/theory.md §2.4).
  static TransferFunction constant(glm::dvec3 rgb, double tau);

  /// Isosurfaces only, no continuous part (zero attenuation everywhere).
  static TransferFunction isosurfaces_only(std::vector<Isosurface> isos);

  glm::dvec3 color(double x) const;    ///< piecewise-linear colour at x
  double attenuation(double x) const;  ///< piecewise-linear attenuation at x

  const std::vector<ColorPoint>& color_points() const { return colors_; }
  const std::vector<AttenuationPoint>& attenuation_points() const { return attenuation_; }
  const std::vector<Isosurface>& isosurfaces() const { return isosurfaces_; }
  const std::optional<std::pair<double, double>>& domain() const { return domain_; }

  /// The domain in data units: the given one, else [vmin, vmax] (widened to
  /// a non-empty interval when vmin == vmax).
  std::pair<double, double> domain_or(double vmin, double vmax) const;

  TransferFunction with_isosurfaces(std::vector<Isosurface> isos) const;

  /// What users of the standard integral build today: every isosurface
  /// becomes a tent of attenuation of full width `width` (normalised) around
  /// its value, of area -ln(1 - opacity) (opacity capped at 0.999), so a
  /// crossing where the normalised value changes by one domain per world
  /// unit gets the isosurface's opacity, and any other crossing does not.
  /// Colours inside the tent are the isosurface's. `lo`, `hi`: the domain.
  TransferFunction with_isosurface_peaks(double width, double lo, double hi) const;

 private:
  std::vector<ColorPoint> colors_;
  std::vector<AttenuationPoint> attenuation_;
  std::vector<Isosurface> isosurfaces_;
  std::optional<std::pair<double, double>> domain_;
};

}  // namespace clrender
