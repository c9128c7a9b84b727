#include "render/empty_space.hpp"

#include <algorithm>
#include <cstddef>
#include <limits>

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
  g.lo.assign(cells, std::numeric_limits<float>::infinity());
  g.hi.assign(cells, -std::numeric_limits<float>::infinity());
  // A macro-cell is the union of whole blocks (its size is a multiple of
  // the block's, and both include their far faces): the blocks' ranges,
  // measured with the volume, fold into it.
  const BlockRanges& b = volume.block_ranges();
  const int per = g.cell / BlockRanges::kBlock;
  for (int bz = 0; bz < b.dims.z; ++bz)
    for (int by = 0; by < b.dims.y; ++by)
      for (int bx = 0; bx < b.dims.x; ++bx) {
        const std::size_t from = (std::size_t(bz) * b.dims.y + by) * b.dims.x + bx;
        const std::size_t to =
            (std::size_t(bz / per) * g.dims.y + by / per) * g.dims.x + bx / per;
        g.lo[to] = std::min(g.lo[to], b.lo[from]);
        g.hi[to] = std::max(g.hi[to], b.hi[from]);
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
