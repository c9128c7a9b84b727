#pragma once
// Empty-space skipping (kernels/raymarch.cl, skip_empty): a min/max grid of
// macro-cells, built once per volume, and the cells a transfer function
// leaves empty, decided once per transfer function.
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <cstdint>
#include <glm/common.hpp>
#include <glm/vec3.hpp>
#include <vector>

namespace clrender::detail {

struct MacroGrid {
  glm::ivec3 dims{0};
  std::vector<float> lo, hi;  ///< value range per cell (x fastest), data units
};

/// Macro-cells per axis for a volume (CLR_MACRO_CELL voxels each).
glm::ivec3 macro_dims(const Volume& volume);

/// The value range of each macro-cell, over its voxels including those on
/// its far faces (shared with the next cell), which bound the trilinear
/// interpolant anywhere inside it.
MacroGrid build_macro_grid(const Volume& volume);

/// 1 for each cell in which no segment can contribute: the transfer
/// function's attenuation is zero over the cell's normalised value range
/// widened by `margin` (the reach of table and 1D-lookup interpolation), and
/// no isosurface (normalised values) lies in that range.
std::vector<std::uint8_t> empty_cells(const MacroGrid& grid, const TransferFunction& tf,
                                      const std::vector<double>& iso_values, double value_lo,
                                      double value_scale, double margin);

}  // namespace clrender::detail
