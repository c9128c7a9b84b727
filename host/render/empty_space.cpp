#include "render/empty_space.hpp"

#include <algorithm>
#include <cstddef>

namespace clrender::detail {
namespace {

// Largest attenuation over [a, b]: piecewise linear, so at an end or a
// control point.
double max_attenuation(const TransferFunction& tf, double a, double b) {
  double m = std::max(tf.attenuation(a), tf.attenuation(b));
  for (const auto& p : tf.attenuation_points()) {
    if (p.x > a && p.x < b) m = std::max(m, p.tau);
  }
  return m;
}

}  // namespace

int macro_cell_size(glm::ivec3 dims) {
  const int largest = std::max(dims.x, std::max(dims.y, dims.z));
  int cell = 8;
  while (cell < 32 && largest > 24 * cell) cell *= 2;
  return cell;
}

glm::ivec3 macro_dims(const Volume& volume) {
  return (volume.dims() - 2) / macro_cell_size(volume.dims()) + 1;  // ceil((dims - 1) / cell)
}

MacroGrid build_macro_grid(const Volume& volume) {
  MacroGrid g;
  g.dims = macro_dims(volume);
  g.cell = macro_cell_size(volume.dims());
  const std::size_t cells = std::size_t(g.dims.x) * g.dims.y * g.dims.z;
  g.lo.assign(cells, 0.0f);
  g.hi.assign(cells, 0.0f);
  const glm::ivec3 n = volume.dims();
  for (int cz = 0; cz < g.dims.z; ++cz)
    for (int cy = 0; cy < g.dims.y; ++cy)
      for (int cx = 0; cx < g.dims.x; ++cx) {
        const glm::ivec3 c0 = glm::ivec3(cx, cy, cz) * g.cell;
        const glm::ivec3 c1 = glm::min(c0 + g.cell, n - 1);
        double lo = volume.voxel(c0.x, c0.y, c0.z), hi = lo;
        for (int k = c0.z; k <= c1.z; ++k)
          for (int j = c0.y; j <= c1.y; ++j)
            for (int i = c0.x; i <= c1.x; ++i) {
              const double v = volume.voxel(i, j, k);
              lo = std::min(lo, v);
              hi = std::max(hi, v);
            }
        const std::size_t idx = (std::size_t(cz) * g.dims.y + cy) * g.dims.x + cx;
        g.lo[idx] = float(lo);
        g.hi[idx] = float(hi);
      }
  return g;
}

std::vector<std::uint8_t> empty_cells(const MacroGrid& grid, const TransferFunction& tf,
                                      const std::vector<double>& iso_values, double value_lo,
                                      double value_scale, double margin) {
  std::vector<std::uint8_t> empty(grid.lo.size(), 0);
  for (std::size_t i = 0; i < empty.size(); ++i) {
    const double a = (grid.lo[i] - value_lo) * value_scale - margin;
    const double b = (grid.hi[i] - value_lo) * value_scale + margin;
    if (max_attenuation(tf, a, b) > 0.0) continue;
    const bool crossed = std::any_of(iso_values.begin(), iso_values.end(),
                                     [&](double v) { return v >= a && v <= b; });
    empty[i] = crossed ? 0 : 1;
  }
  return empty;
}

std::vector<std::uint8_t> empty_distances(glm::ivec3 dims,
                                          const std::vector<std::uint8_t>& empty) {
  // Breadth-first from every non-empty cell over the 26 neighbours: path
  // length on that graph is the chessboard distance.
  constexpr std::uint8_t kFar = 255;
  std::vector<std::uint8_t> dist(empty.size(), kFar);
  std::vector<std::size_t> front, next;
  for (std::size_t i = 0; i < empty.size(); ++i) {
    if (!empty[i]) {
      dist[i] = 0;
      front.push_back(i);
    }
  }
  const auto index = [&](int x, int y, int z) {
    return (std::size_t(z) * std::size_t(dims.y) + std::size_t(y)) * std::size_t(dims.x) +
           std::size_t(x);
  };
  for (int d = 1; d < kFar && !front.empty(); ++d) {
    next.clear();
    for (const std::size_t i : front) {
      const int x = int(i % std::size_t(dims.x));
      const int y = int(i / std::size_t(dims.x) % std::size_t(dims.y));
      const int z = int(i / (std::size_t(dims.x) * std::size_t(dims.y)));
      for (int k = std::max(z - 1, 0); k <= std::min(z + 1, dims.z - 1); ++k)
        for (int j = std::max(y - 1, 0); j <= std::min(y + 1, dims.y - 1); ++j)
          for (int h = std::max(x - 1, 0); h <= std::min(x + 1, dims.x - 1); ++h) {
            const std::size_t n = index(h, j, k);
            if (dist[n] == kFar) {
              dist[n] = std::uint8_t(d);
              next.push_back(n);
            }
          }
    }
    front.swap(next);
  }
  return dist;
}

}  // namespace clrender::detail
