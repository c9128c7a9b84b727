#include "render/bricks.hpp"

#include "render/kernel_params.hpp"

#include <algorithm>
#include <clrender/error.hpp>
#include <cmath>
#include <functional>
#include <glm/geometric.hpp>
#include <string>

namespace clrender::detail {

int brick_ghost(const Volume& volume, const RenderSettings& settings) {
  return brick_ghost(volume.spacing(), settings);
}

int brick_ghost(glm::dvec3 spacing, const RenderSettings& settings) {
  const glm::dvec3 inv = 1.0 / spacing;
  // step_world: step_voxels times the finest spacing.
  const double step = settings.step_voxels * std::min({spacing.x, spacing.y, spacing.z});
  const double step_voxels = step * std::max(inv.x, std::max(inv.y, inv.z));
  return int(std::ceil(step_voxels)) + 2;
}

std::vector<Brick> split_bricks(glm::ivec3 dims, glm::ivec3 grid, int ghost) {
  for (int a = 0; a < 3; ++a) {
    if (grid[a] < 1 || grid[a] > dims[a] - 1) {
      throw InputError("bricks: " + std::to_string(grid[a]) + " along " + "xyz"[a] +
                       " for a volume of " + std::to_string(dims[a]) +
                       " voxels there (at most one brick per cell, " +
                       std::to_string(dims[a] - 1) + ")");
    }
  }
  const auto face = [&](int a, int b) {
    return int((long long)b * (dims[a] - 1) / grid[a]);
  };
  std::vector<Brick> out;
  for (int z = 0; z < grid.z; ++z)
    for (int y = 0; y < grid.y; ++y)
      for (int x = 0; x < grid.x; ++x) {
        Brick b;
        b.index = {x, y, z};
        for (int a = 0; a < 3; ++a) {
          const int i = b.index[a];
          b.own_lo[a] = face(a, i);
          b.own_hi[a] = face(a, i + 1);
          b.open_lo[a] = i == 0;
          b.open_hi[a] = i == grid[a] - 1;
          const int lo = std::max(0, b.own_lo[a] - ghost);
          const int hi = std::min(dims[a] - 1, b.own_hi[a] + ghost);
          b.origin[a] = lo;
          b.dims[a] = hi - lo + 1;
        }
        out.push_back(b);
      }
  return out;
}

std::vector<Brick> stored_bricks(const Volume& volume, glm::ivec3 grid, int ghost) {
  std::vector<Brick> all = split_bricks(volume.dims(), grid, ghost);
  if (!volume.is_part()) return all;
  const VoxelBox box = volume.stored();
  for (Brick& b : all) {
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      inside &= b.origin[a] >= box.lo[a] && b.origin[a] + b.dims[a] <= box.lo[a] + box.dims[a];
    }
    if (!inside) continue;
    b.origin = box.lo;
    b.dims = box.dims;
  }
  return all;
}

void check_stored(const Volume& volume, const Brick& b) {
  const VoxelBox box = volume.stored();
  for (int a = 0; a < 3; ++a) {
    if (b.origin[a] < box.lo[a] || b.origin[a] + b.dims[a] > box.lo[a] + box.dims[a]) {
      throw Error("Renderer: the volume part holds voxels " + std::to_string(box.lo[a]) + " to " +
                  std::to_string(box.lo[a] + box.dims[a] - 1) + " of axis " + std::to_string(a) +
                  ", not all of its brick's " + std::to_string(b.origin[a]) + " to " +
                  std::to_string(b.origin[a] + b.dims[a] - 1));
    }
  }
}

bool stored_slab(const Volume& volume, const Brick& b) {
  const VoxelBox box = volume.stored();
  return b.origin.x == box.lo.x && b.origin.y == box.lo.y && b.dims.x == box.dims.x &&
         b.dims.y == box.dims.y;
}

std::size_t brick_bytes(const Brick& b, VoxelType type) {
  return std::size_t(b.dims.x) * std::size_t(b.dims.y) * std::size_t(b.dims.z) * voxel_size(type);
}

std::size_t largest_brick_bytes(const std::vector<Brick>& bricks, VoxelType type) {
  std::size_t most = 0;
  for (const Brick& b : bricks) most = std::max(most, brick_bytes(b, type));
  return most;
}

glm::ivec3 fitting_bricks(const Volume& volume, glm::ivec3 requested, int ghost,
                          unsigned long long max_bytes, bool slabs) {
  const glm::ivec3 n = volume.dims();
  glm::ivec3 grid = requested;
  for (;;) {
    const std::vector<Brick> bricks = split_bricks(n, grid, ghost);
    const std::size_t bytes = largest_brick_bytes(bricks, volume.type());
    if (bytes <= max_bytes && bytes / voxel_size(volume.type()) <= kMaxBrickVoxels) return grid;
    if (slabs && grid.x == 1 && grid.y == 1 && grid.z < std::min(n.z - 1, kMaxBricksPerAxis)) {
      grid.z = std::min({grid.z * 2, n.z - 1, kMaxBricksPerAxis});
      continue;
    }
    // Halve the axis whose bricks are longest.
    int axis = -1;
    double longest = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double len = double(n[a] - 1) / grid[a];
      if (len > longest && grid[a] * 2 <= std::min(n[a] - 1, kMaxBricksPerAxis)) {
        longest = len;
        axis = a;
      }
    }
    if (axis < 0) return grid;  // as fine as it goes: the caller's checks refuse it
    grid[axis] *= 2;
  }
}

std::vector<int> visibility_order(const std::vector<Brick>& bricks, glm::ivec3 grid,
                                  bool perspective, glm::dvec3 eye_idx, glm::dvec3 forward_idx) {
  std::vector<int> order;
  order.reserve(bricks.size());
  const auto at = [&](int x, int y, int z) { return (z * grid.y + y) * grid.x + x; };
  // Bricks [lo, hi) of the grid; split at the middle of the axis with most.
  std::function<void(glm::ivec3, glm::ivec3)> visit = [&](glm::ivec3 lo, glm::ivec3 hi) {
    const glm::ivec3 n = hi - lo;
    if (n.x * n.y * n.z == 1) {
      order.push_back(at(lo.x, lo.y, lo.z));
      return;
    }
    int a = 0;
    for (int c = 1; c < 3; ++c) {
      if (n[c] > n[a]) a = c;
    }
    const int mid = lo[a] + n[a] / 2;
    glm::ivec3 lo_hi = hi, hi_lo = lo;
    lo_hi[a] = mid;
    hi_lo[a] = mid;
    // The plane between the halves: the owned face of brick `mid`.
    glm::ivec3 probe = lo;
    probe[a] = mid;
    const double plane = bricks[std::size_t(at(probe.x, probe.y, probe.z))].own_lo[a];
    const bool low_first = perspective ? eye_idx[a] < plane : forward_idx[a] >= 0.0;
    if (low_first) {
      visit(lo, lo_hi);
      visit(hi_lo, hi);
    } else {
      visit(hi_lo, hi);
      visit(lo, lo_hi);
    }
  };
  visit(glm::ivec3(0), grid);
  return order;
}

PixelRect screen_rect(const RayFrame& frame, glm::dvec3 lo, glm::dvec3 hi, int width, int height) {
  const PixelRect all{0, 0, width, height};
  // Pixel (px, py) looks along forward + su right + sv up (perspective) or
  // from eye + su right + sv up (orthographic), su = 2 (px + 1/2) / W - 1,
  // sv = 1 - 2 (py + 1/2) / H; right and up are orthogonal to forward.
  const double rr = glm::dot(frame.right, frame.right), uu = glm::dot(frame.up, frame.up);
  double su_lo = INFINITY, su_hi = -INFINITY, sv_lo = INFINITY, sv_hi = -INFINITY;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
    const glm::dvec3 v = p - frame.eye;
    double su = glm::dot(v, frame.right) / rr, sv = glm::dot(v, frame.up) / uu;
    if (frame.projection == Projection::Perspective) {
      const double z = glm::dot(v, frame.forward);
      if (!(z > 1e-9)) return all;
      su /= z;
      sv /= z;
    }
    su_lo = std::min(su_lo, su);
    su_hi = std::max(su_hi, su);
    sv_lo = std::min(sv_lo, sv);
    sv_hi = std::max(sv_hi, sv);
  }
  if (!(std::isfinite(su_lo) && std::isfinite(su_hi) && std::isfinite(sv_lo) && std::isfinite(sv_hi))) {
    return all;
  }
  // px = (su + 1) W / 2 - 1/2; py = (1 - sv) H / 2 - 1/2.
  const auto clampi = [](double v, int n) { return int(std::clamp(v, 0.0, double(n))); };
  PixelRect r;
  r.x0 = clampi(std::floor((su_lo + 1.0) * width / 2.0 - 0.5) - 2.0, width);
  r.x1 = clampi(std::ceil((su_hi + 1.0) * width / 2.0 - 0.5) + 3.0, width);
  r.y0 = clampi(std::floor((1.0 - sv_hi) * height / 2.0 - 0.5) - 2.0, height);
  r.y1 = clampi(std::ceil((1.0 - sv_lo) * height / 2.0 - 0.5) + 3.0, height);
  return r;
}

PixelRect brick_rect(const Volume& volume, const RayFrame& frame, const Brick& b, int width,
                     int height) {
  const glm::dvec3 lo = volume.origin() + glm::dvec3(b.own_lo) * volume.spacing();
  const glm::dvec3 hi = volume.origin() + glm::dvec3(b.own_hi) * volume.spacing();
  return screen_rect(frame, lo, hi, width, height);
}

std::vector<int> frame_order(const Volume& volume, const RayFrame& frame,
                             const std::vector<Brick>& bricks, glm::ivec3 grid) {
  const glm::dvec3 inv = 1.0 / volume.spacing();
  return visibility_order(bricks, grid, frame.projection == Projection::Perspective,
                          (frame.eye - volume.origin()) * inv, frame.forward * inv);
}

}  // namespace clrender::detail
