#include "native_march.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

namespace clrender::bench {
namespace {

constexpr int kPacket = 16;  // rays per packet: a 4 x 4 tile, as the kernel's lanes
constexpr int kTile = 4;

// 16 lanes in GCC's vector extensions: arithmetic, comparisons (masks of 0
// or -1) and ?: work lane-wise; -march=native maps them to AVX-512 (or two
// AVX2 halves). GCC 12 does not vectorise the plain per-ray loop on its own
// ("no vectype" for the load that feeds the termination mask), so the
// packet is written on these types directly, like the kernel's lanes.
using vf = float __attribute__((vector_size(4 * kPacket)));
using vi = int __attribute__((vector_size(4 * kPacket)));

inline vf vmin(vf a, vf b) { return a < b ? a : b; }
inline vf vmax(vf a, vf b) { return a > b ? a : b; }
inline vi vclamp(vi a, int lo, int hi) { return a < lo ? lo : (a > hi ? hi : a); }
inline vf vclamp(vf a, float lo, float hi) { return vmin(vmax(a, vf{} + lo), vf{} + hi); }
inline vf vabs(vf a) { return a < 0.0f ? -a : a; }
inline vf to_float(vi a) { return __builtin_convertvector(a, vf); }
inline vi to_int(vf a) { return __builtin_convertvector(a, vi); }  // truncates

// exp(x) for x <= 0 (optical depths): x = n ln 2 + r, |r| <= ln 2 / 2, a
// degree-6 Taylor polynomial for e^r (relative error below 2e-7), 2^n from
// the exponent bits; below -87 the result is 0.
inline vf vexp_neg(vf x) {
  const vi underflow = x < -87.0f;
  x = vmax(x, vf{} - 87.0f);
  const vf n = to_float(to_int(x * 1.44269504f - 0.5f));  // round to nearest; x <= 0
  const vf r = (x - n * 0.693359375f) + n * 2.12194440e-4f;
  vf p = vf{} + (1.0f / 720.0f);
  p = p * r + (1.0f / 120.0f);
  p = p * r + (1.0f / 24.0f);
  p = p * r + (1.0f / 6.0f);
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  const vi bits = (to_int(n) + 127) << 23;
  vf scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return underflow ? vf{} : p * scale;
}

// Stage K of the 8-row transpose (kernels/lanes.clh, transpose_stage): rows
// whose index differs in bit K swap it with bit K of the element position.
// __builtin_shufflevector is in GCC 12 and clang.
template <int K>
void transpose_stage(vf rows[8]) {
  for (int j = 0; j < 8; ++j) {
    if (j & (1 << K)) continue;
    const vf a = rows[j], b = rows[j | (1 << K)];
    if constexpr (K == 0) {
      rows[j] =
          __builtin_shufflevector(a, b, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
      rows[j | 1] =
          __builtin_shufflevector(a, b, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    } else if constexpr (K == 1) {
      rows[j] =
          __builtin_shufflevector(a, b, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
      rows[j | 2] =
          __builtin_shufflevector(a, b, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    } else {
      rows[j] =
          __builtin_shufflevector(a, b, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
      rows[j | 4] =
          __builtin_shufflevector(a, b, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    }
  }
}

struct Packet {
  vf ox, oy, oz;  // index-space origin
  vf ux, uy, uz;  // index-space direction per world length
  vf dx, dy, dz;  // world direction
  vf x_near, x_far;
  vi segments;
};

void march_tile(const std::uint16_t* vol, const detail::RenderParams& P, const float* tf, int tx,
                int ty, float* out, std::uint64_t& samples) {
  Packet R;
  const int nx = P.dims.x, nxy = P.dims.x * P.dims.y;
  const float hx = float(P.dims.x - 1), hy = float(P.dims.y - 1), hz = float(P.dims.z - 1);
  const float d = P.step_world;
  // Ray set-up, once per ray: scalar.
  for (int k = 0; k < kPacket; ++k) {
    const int px = tx * kTile + k % kTile, py = ty * kTile + k / kTile;
    const float su = 2.0f * (float(px) + 0.5f) / float(P.width) - 1.0f;
    const float sv = 1.0f - 2.0f * (float(py) + 0.5f) / float(P.height);
    float o[3], dir[3];
    const float* e = &P.eye.x;
    const float* f = &P.forward.x;
    const float* r = &P.right.x;
    const float* u = &P.up.x;
    for (int a = 0; a < 3; ++a) {
      if (P.projection == CLR_PROJECTION_PERSPECTIVE) {
        o[a] = e[a];
        dir[a] = f[a] + su * r[a] + sv * u[a];
      } else {
        o[a] = e[a] + su * r[a] + sv * u[a];
        dir[a] = f[a];
      }
    }
    if (P.projection == CLR_PROJECTION_PERSPECTIVE) {
      const float inv = 1.0f / std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      for (float& c : dir) c *= inv;
    }
    const float* org = &P.origin.x;
    const float* isp = &P.inv_spacing.x;
    float oi[3], ui[3], t_near = 0.0f, t_far = 1e30f;
    const float hi[3] = {hx, hy, hz};
    for (int a = 0; a < 3; ++a) {
      oi[a] = (o[a] - org[a]) * isp[a];
      ui[a] = dir[a] * isp[a];
      const float uu = std::fabs(ui[a]) < 1e-30f ? std::copysign(1e-30f, ui[a]) : ui[a];
      const float t0 = (0.0f - oi[a]) / uu, t1 = (hi[a] - oi[a]) / uu;
      t_near = std::max(t_near, std::min(t0, t1));
      t_far = std::min(t_far, std::max(t0, t1));
    }
    R.ox[k] = oi[0], R.oy[k] = oi[1], R.oz[k] = oi[2];
    R.ux[k] = ui[0], R.uy[k] = ui[1], R.uz[k] = ui[2];
    R.dx[k] = dir[0], R.dy[k] = dir[1], R.dz[k] = dir[2];
    R.x_near[k] = t_near;
    R.x_far[k] = t_far;
    const bool in = px < P.width && py < P.height && t_far > t_near;
    R.segments[k] = in ? int(std::ceil((t_far - t_near) / d)) : 0;
  }
  vf ar{}, ag{}, ab{}, aa{};
  // Counted here and added once: the threads' totals share a cache line.
  std::uint64_t marched = 0;
  const float tf_max = float(P.tf_size - 1);
  // Voxels b and b + 1 of every lane, as one 32-bit load per lane.
  const auto pair = [vol](vi b, vf& lo, vf& hi) {
    vi w;
    for (int k = 0; k < kPacket; ++k) {
      std::uint32_t word;
      std::memcpy(&word, vol + b[k], 4);
      w[k] = int(word);
    }
    lo = to_float(w & 0xffff);
    hi = to_float((w >> 16) & 0xffff);
  };
  // Entries ti and ti + 1 of every lane, one vector per component (rows
  // 0-3: entry ti's r, g, b, tau; rows 4-7: entry ti + 1's), as the kernel
  // does it (classify.clh): each lane's 8 floats loaded as half a row, the 8
  // rows (lanes j and j + 8) transposed in three stages of shuffles.
  const auto entries = [tf](vi ti, vf rows[8]) {
    for (int j = 0; j < 8; ++j) {
      float row[kPacket];
      std::memcpy(row, tf + 4 * ti[j], 32);
      std::memcpy(row + 8, tf + 4 * ti[j + 8], 32);
      std::memcpy(&rows[j], row, sizeof row);
    }
    transpose_stage<0>(rows);
    transpose_stage<1>(rows);
    transpose_stage<2>(rows);
  };
  for (int i = 0;; ++i) {
    // One sample per lane.
    const vi active = (vi{} + i < R.segments) & (aa < P.termination_opacity);
    int live = 0;
    for (int k = 0; k < kPacket; ++k) live -= active[k];
    if (live == 0) break;
    marched += std::uint64_t(live);
    const vf xa = R.x_near + float(i) * d;
    const vf len = vmin(xa + d, R.x_far) - xa;
    const vf x = xa + 0.5f * len;
    const vf px = R.ox + x * R.ux, py = R.oy + x * R.uy, pz = R.oz + x * R.uz;
    const vi ix = vclamp(to_int(px), 0, P.dims.x - 2);
    const vi iy = vclamp(to_int(py), 0, P.dims.y - 2);
    const vi iz = vclamp(to_int(pz), 0, P.dims.z - 2);
    const vf fx = vclamp(px - to_float(ix), 0.0f, 1.0f);
    const vf fy = vclamp(py - to_float(iy), 0.0f, 1.0f);
    const vf fz = vclamp(pz - to_float(iz), 0.0f, 1.0f);
    const vi b = ix + nx * iy + nxy * iz;
    vf c000, c100, c010, c110, c001, c101, c011, c111;
    pair(b, c000, c100);
    pair(b + nx, c010, c110);
    pair(b + nxy, c001, c101);
    pair(b + (nxy + nx), c011, c111);
    const vf a00 = c000 + fx * (c100 - c000), a10 = c010 + fx * (c110 - c010);
    const vf a01 = c001 + fx * (c101 - c001), a11 = c011 + fx * (c111 - c011);
    const vf b0 = a00 + fy * (a10 - a00), b1 = a01 + fy * (a11 - a01);
    const vf d0 = (c100 - c000) + fy * ((c110 - c010) - (c100 - c000));
    const vf d1 = (c101 - c001) + fy * ((c111 - c011) - (c101 - c001));
    const vf e0 = a10 - a00, e1 = a11 - a01;
    const vf gx = (d0 + fz * (d1 - d0)) * P.inv_spacing.x;
    const vf gy = (e0 + fz * (e1 - e0)) * P.inv_spacing.y;
    const vf gz = (b1 - b0) * P.inv_spacing.z;
    const vf s = ((b0 + fz * (b1 - b0)) - P.value_lo) * P.value_scale;
    const vf t = vclamp(s, 0.0f, 1.0f) * tf_max;
    const vi ti = vclamp(to_int(t), 0, P.tf_size - 2);
    const vf tw = t - to_float(ti);
    const vf along = vabs(gx * R.dx + gy * R.dy + gz * R.dz) * P.value_scale;
    vf e[8];
    entries(ti, e);
    const vf tau = e[3] + tw * (e[7] - e[3]);
    const vf alpha = active ? 1.0f - vexp_neg(-(tau * along * len)) : vf{};
    const vf w = (1.0f - aa) * alpha;
    ar += w * (e[0] + tw * (e[4] - e[0]));
    ag += w * (e[1] + tw * (e[5] - e[1]));
    ab += w * (e[2] + tw * (e[6] - e[2]));
    aa += w;
  }
  samples += marched;
  for (int k = 0; k < kPacket; ++k) {
    const int px = tx * kTile + k % kTile, py = ty * kTile + k / kTile;
    if (px >= P.width || py >= P.height) continue;
    float* o = out + (std::size_t(py) * P.width + px) * 4;
    o[0] = ar[k], o[1] = ag[k], o[2] = ab[k], o[3] = aa[k];
  }
}

}  // namespace

NativeResult native_march(const Volume& volume, const detail::RenderParams& params,
                          const std::vector<detail::Float4>& tf, int threads) {
  NativeResult result;
  result.rgba.assign(std::size_t(params.width) * params.height * 4, 0.0f);
  const auto* vol = reinterpret_cast<const std::uint16_t*>(volume.bytes().data());
  const int tiles_x = (params.width + kTile - 1) / kTile;
  const int tiles_y = (params.height + kTile - 1) / kTile;
  std::vector<std::uint64_t> counts(std::size_t(threads), 0);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (int ty = t; ty < tiles_y; ty += threads)  // interleaved rows of tiles
        for (int tx = 0; tx < tiles_x; ++tx)
          march_tile(vol, params, &tf[0].x, tx, ty, result.rgba.data(), counts[t]);
    });
  }
  for (auto& th : pool) th.join();
  for (auto c : counts) result.samples += c;
  return result;
}

}  // namespace clrender::bench
