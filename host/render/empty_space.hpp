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
  int cell = 0;               ///< voxels per axis of a cell (macro_cell_size)
  std::vector<float> lo, hi;  ///< value range per cell (x fastest), data units
};

/// Voxels per axis of a macro-cell for a volume of `dims`: 8, 16 or 32, growing with
/// the largest dimension (8 up to 192 voxels, 16 up to 384, then 32), since
/// features span more voxels in finer volumes while a cell costs a look per
/// ray crossing it. Measured on the bench scenes at 128^3, 256^3 and 512^3
/// (docs/performance.md): each size was fastest where this picks it.
int macro_cell_size(glm::ivec3 dims);

/// Macro-cells per axis for a volume (macro_cell_size voxels each).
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

/// For each cell of a grid of `dims` cells, its chessboard distance (in cells,
/// at most 255) to the nearest cell that is not `empty`: 0 for those, and
/// k >= 1 where every cell less than k away on each axis is empty, so a ray
/// inside the cell may skip to where it leaves that (2k - 1)-cell cube.
/// Cells outside the grid count as empty (rays end at the volume's box).
std::vector<std::uint8_t> empty_distances(glm::ivec3 dims, const std::vector<std::uint8_t>& empty);

}  // namespace clrender::detail
