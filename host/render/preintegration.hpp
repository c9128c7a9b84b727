#pragma once
// Pre-integration tables (docs/theory.md §4): the scale-invariant 2D table
// (s_f, s_b), and the standard tables of Engel et al. for a fixed step d (2D)
// and for varying steps (3D: s_f, s_b, d). Positions are normalised to the
// transfer-function domain; table entry (f, b) holds s_f = f / (n - 1),
// s_b = b / (n - 1) as premultiplied (r, g, b, alpha).
#include <clrender/transfer_function.hpp>
#include <glm/vec4.hpp>
#include <vector>

#include "cl/device_impl.hpp"
#include "shared_types.h"

namespace clrender::detail {

/// Sub-steps per table cell in the scale-invariant construction (O(n) work).
constexpr int kPreintegrationSubsteps = 64;
/// Sub-steps per entry of the standard tables (O(n^2 depth) work).
constexpr int kStandardSubsteps = 32;

/// Integrals of (c tau, tau) over the `count - 1` equal sub-steps of
/// [lo, hi] (normalised; outside [0, 1] the transfer function holds its end
/// values): (dK_r, dK_g, dK_b, dT) with K = int c tau, T = int tau. Exact
/// (Simpson's rule on each piece between control points, exact for these
/// quadratics) in double, rounded once to float.
std::vector<Float4> prefix_steps(const TransferFunction& tf, double lo, double hi, int count);

/// Running sums of `prefix_steps` from 0 (count entries), accumulated in
/// double: K(x) and T(x) at the sub-step boundaries.
std::vector<Float4> prefix_sums(const TransferFunction& tf, int count);

/// A table built on the device, and the kernels' time from profiling events.
struct PreintegratedTable {
  cl::Buffer buffer;  ///< n * n (scale-invariant) or depth * n * n (standard) Float4
  double kernel_ms = 0.0;
};

/// The scale-invariant table: O(n * substeps) cells, then O(n^2) rows.
PreintegratedTable build_scale_invariant_table(DeviceImpl& dev, const TransferFunction& tf, int n);
/// The standard 3D table for segment lengths d_max k / (depth - 1); its last
/// slice is the 2D table of the step d_max.
PreintegratedTable build_standard_table(DeviceImpl& dev, const TransferFunction& tf, int n,
                                        int depth, double d_max);

/// Index of entry (f, b), b = -1 .. n, of an n-row scale-invariant table.
inline std::size_t si_table_index(int n, int f, int b) {
  return std::size_t(f) * std::size_t(n + 2) + std::size_t(b + 1);
}
/// Entries of an n-row scale-invariant table.
inline std::size_t si_table_entries(int n) { return std::size_t(n) * std::size_t(n + 2); }

/// Reads a device table back (for tests and tools).
std::vector<Float4> read_table(DeviceImpl& dev, const cl::Buffer& buffer, std::size_t entries);

/// Front-to-back compositing in double, for the CPU references.
void composite_reference(glm::dvec4& acc, glm::dvec3 assoc, double alpha);

/// CPU references by brute-force quadrature of the definitions (double):
/// integrate the exact transfer function from s_f to s_b in `steps` steps.
glm::dvec4 reference_scale_invariant_entry(const TransferFunction& tf, double s_f, double s_b,
                                           int steps = 4000);
/// Standard: s linear from s_f to s_b over a physical length d.
glm::dvec4 reference_standard_entry(const TransferFunction& tf, double s_f, double s_b, double d,
                                    int steps = 4000);

}  // namespace clrender::detail
