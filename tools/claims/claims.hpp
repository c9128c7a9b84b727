#pragma once
// The paper's claims as measurements. Each function renders small versions
// of gallery scenes (tools/gallery/scenes) on the device and measures the
// quantity its figure is about. `clrender_claims` prints them for the
// gallery; tests/render/test_claims.cpp asserts them: one implementation of
// each measurement serves both.
//
// All scenes evaluate the built-in field in closed form (FieldEvaluation::
// Analytic), so the crossings of an isosurface along a ray can be counted on
// the same closed form, independently of the renderer (see
// crossing_pixels).
#include <clrender/device.hpp>
#include <clrender/renderer.hpp>
#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

namespace clrender::claims {

/// Count, mean, extremes and standard deviation of a set of values.
struct Spread {
  std::size_t count = 0;
  double mean = 0.0, min = 0.0, max = 0.0, std = 0.0;
};
Spread spread_of(const std::vector<double>& values);

/// One pixel of an isosurface-only scene whose ray crosses the isosurface
/// `crossings` >= 1 times, all crossings labelled `label`, and its alpha
/// under both integrals.
struct PixelCrossings {
  int x = 0, y = 0;
  int crossings = 0;
  int label = 0;
  double alpha_standard = 0.0, alpha_scale_invariant = 0.0;
  /// Sum over the crossings of 1 / |ds/dxi|, the closed form's derivative
  /// along the ray in transfer-function domains per world unit.
  double inverse_slope_sum = 0.0;
  /// Largest |C - alpha c_iso| of the scale-invariant pixel's premultiplied
  /// colour: an isosurface of one colour composites to alpha times it.
  double colour_error_scale_invariant = 0.0;
};

/// What the standard integral's attenuation peak of area -ln(1 - opacity)
/// (TransferFunction::with_isosurface_peaks) gives a ray where the field is
/// locally linear across the peak: 1 - exp(ln(1 - opacity) sum 1/|ds/dxi|).
double standard_peak_alpha(double opacity, double inverse_slope_sum);

/// Pearson correlation of two equally long sets of values.
double correlation(const std::vector<double>& a, const std::vector<double>& b);

/// The opacity per crossing of a ray of alpha A with k crossings:
/// 1 - (1 - A)^(1/k), the geometric mean of the crossings' opacities.
double per_crossing(double alpha, int crossings);

/// A scene of one isosurface and no continuous transfer function.
struct CrossingScene {
  Volume volume;  ///< sampled from a built-in field (its closed form counts the crossings)
  Isosurface iso;
  Camera camera;
  RenderSettings settings;  ///< rendered under both integrals
  /// Label of a crossing at a point of the field's native domain (e.g. which
  /// component of the isosurface it lies on); pixels whose crossings carry
  /// different labels are left out. Null: every crossing is labelled 0.
  std::function<int(glm::dvec3)> label;
};

/// Renders `scene` under both integrals and returns the pixels whose rays
/// cross the isosurface cleanly.
///
/// Method: the crossings are counted on the closed-form field along each
/// pixel's ray (the camera's own RayFrame), sampled four times finer than
/// the renderer's step. A ray is kept when it crosses at least once and
/// every two consecutive crossings lie more than two steps apart, so that
/// no segment of the renderer can hold two of them (a grazing ray that
/// enters and leaves within one segment is invisible to any sampler). The
/// images are rendered without early termination, silhouettes or shading,
/// so a ray's alpha is A = 1 - prod_i (1 - a_i) over its k crossings and
/// per_crossing(A, k) is the geometric-mean opacity of a crossing: exactly
/// the isosurface's opacity for the scale-invariant integral (docs/theory.md §6),
/// and whatever the gradient makes of the attenuation peak for the
/// standard one.
std::vector<PixelCrossings> crossing_pixels(Device& device, const CrossingScene& scene);

/// A measurement under both integrals.
struct IntegralPair {
  Spread standard, scale_invariant;
};

/// Figure 1(b) vs 1(c): the red isosurface (value 5, opacity 0.55) around
/// each Coulomb charge, seen by an orthographic camera centred on the charge
/// whose view is scaled with the copy, so the copies appear at the same size
/// and pixel (x, y) of one view corresponds to pixel (x, y) of the others.
struct CopiesClaim {
  double iso_opacity = 0.0;
  std::vector<double> scale;               ///< per component: 1, 1/2, 1/4
  std::vector<IntegralPair> per_crossing;  ///< per component
  /// Largest |A_j - A_0| between corresponding pixels of copy j and the
  /// original, over pixels valid in all views with equal crossing counts.
  double corresponding_max_diff_standard = 0.0;
  double corresponding_max_diff_scale_invariant = 0.0;
  std::size_t corresponding_pixels = 0;
  double colour_error_scale_invariant = 0.0;  ///< largest over the pixels
};
/// `classification`: the gallery scene's (pre-integrated) unless given.
CopiesClaim measure_coulomb_copies(Device& device, int size,
                                   std::optional<Classification> classification = std::nullopt);

/// Figure 8(a) vs 8(b): per-crossing opacity of the Marschner–Lobb
/// isosurface 0.5 (opacity 0.35), the gallery's view.
struct GradientClaim {
  double iso_opacity = 0.0;
  IntegralPair per_crossing;
  /// Correlation of the standard rendering's per-crossing opacity with the
  /// one standard_peak_alpha predicts from the gradient: the variation is
  /// the gradient's doing.
  double standard_gradient_correlation = 0.0;
  /// The law as a law: |rendered - predicted| per pixel, its median and 90th
  /// percentile.
  double law_median_error = 0.0, law_p90_error = 0.0;
  double colour_error_scale_invariant = 0.0;  ///< largest over the pixels
};
GradientClaim measure_marschner_lobb(Device& device, int size,
                                     std::optional<Classification> classification = std::nullopt);

/// Figure 8(c) vs 8(d): per-crossing opacity of the hydrogen 3d_z²
/// isosurface 0.05 (opacity 0.35) on rays through the ring only and through
/// the lobes only (a crossing is on the ring where 3 cos²θ < 1), with the
/// gallery's spacing scale 0.05 (the box [-1, 1]³ like the other fields).
struct RingClaim {
  double iso_opacity = 0.0;
  IntegralPair ring, lobes;
};
RingClaim measure_hydrogen_ring(Device& device, int size);

/// Figure 3(a) vs 3(b): N isosurfaces evenly spaced over the box of the
/// constant transfer function (tau = 4 on the lowest quarter of the Coulomb
/// domain), each of opacity 1 - exp(-4 / (4 N)), against the box itself.
struct StackError {
  int isosurfaces = 0;
  double mean_abs = 0.0, max_abs = 0.0;  ///< |alpha difference| over the image
};
std::vector<StackError> measure_isosurface_stack(Device& device, int size,
                                                 const std::vector<int>& counts);

/// Figure 6: the Coulomb isosurfaces with exact silhouettes lit by one light
/// behind the volume (camera-space direction towards the light; the
/// gallery's 6(b-d) use 0.2, 0.3, -1). Luminance (Rec. 709, linear
/// premultiplied) minus that of the same image with the light switched off
/// (ambient only), over the pixels the image covers. With the light exactly
/// opposite the viewer, (l.n)(v.n) = -(n.v)² <= 0 for every normal, so Phong
/// reflection can add nothing anywhere (up to the perspective's spread of
/// view directions); off axis it adds a little where a surface turns its
/// lit side to the viewer.
struct BacklightClaim {
  std::size_t pixels = 0;
  double ambient_mean = 0.0;
  Spread phong_gain, transmissive_gain;
};
BacklightClaim measure_backlight(Device& device, int size, glm::dvec3 light_direction);

}  // namespace clrender::claims
