#include "native_march.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>

namespace clrender::bench {
namespace {

constexpr int kPacket = 16;  // rays per packet: a 4 x 4 tile, as the kernel's lanes
constexpr int kTile = 4;

struct Packet {
  float ox[kPacket], oy[kPacket], oz[kPacket];  // index-space origin
  float ux[kPacket], uy[kPacket], uz[kPacket];  // index-space direction per world length
  float dx[kPacket], dy[kPacket], dz[kPacket];  // world direction
  float x_near[kPacket], x_far[kPacket];
  int segments[kPacket];
};

void march_tile(const std::uint16_t* vol, const detail::RenderParams& P, const float* tf, int tx,
                int ty, float* out, std::uint64_t& samples) {
  Packet R;
  const int nx = P.dims.x, nxy = P.dims.x * P.dims.y;
  const float hx = float(P.dims.x - 1), hy = float(P.dims.y - 1), hz = float(P.dims.z - 1);
  const float d = P.step_world;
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
  float ar[kPacket] = {}, ag[kPacket] = {}, ab[kPacket] = {}, aa[kPacket] = {};
  const int max_segments = *std::max_element(R.segments, R.segments + kPacket);
  const float tf_max = float(P.tf_size - 1);
  for (int i = 0; i < max_segments; ++i) {
    int live = 0;
    // One sample per lane. Written for the vectoriser, but GCC 12 leaves this
    // loop scalar ("no vectype" for the opacity load that feeds the
    // termination mask), so the reference is scalar code at -O3.
    for (int k = 0; k < kPacket; ++k) {
      // Branch-free, so that the loop vectorises.
      const int active = int(i < R.segments[k]) & int(aa[k] < P.termination_opacity);
      live += active;
      const float xa = R.x_near[k] + float(i) * d;
      const float len = std::fmin(xa + d, R.x_far[k]) - xa;
      const float x = xa + 0.5f * len;
      const float px = R.ox[k] + x * R.ux[k], py = R.oy[k] + x * R.uy[k],
                  pz = R.oz[k] + x * R.uz[k];
      const int ix = std::min(std::max(int(px), 0), P.dims.x - 2);
      const int iy = std::min(std::max(int(py), 0), P.dims.y - 2);
      const int iz = std::min(std::max(int(pz), 0), P.dims.z - 2);
      const float fx = std::fmin(std::fmax(px - float(ix), 0.0f), 1.0f);
      const float fy = std::fmin(std::fmax(py - float(iy), 0.0f), 1.0f);
      const float fz = std::fmin(std::fmax(pz - float(iz), 0.0f), 1.0f);
      const int b = ix + nx * iy + nxy * iz;
      const float c000 = vol[b], c100 = vol[b + 1], c010 = vol[b + nx], c110 = vol[b + nx + 1];
      const float c001 = vol[b + nxy], c101 = vol[b + nxy + 1], c011 = vol[b + nxy + nx],
                  c111 = vol[b + nxy + nx + 1];
      const float a00 = c000 + fx * (c100 - c000), a10 = c010 + fx * (c110 - c010);
      const float a01 = c001 + fx * (c101 - c001), a11 = c011 + fx * (c111 - c011);
      const float b0 = a00 + fy * (a10 - a00), b1 = a01 + fy * (a11 - a01);
      const float d0 = (c100 - c000) + fy * ((c110 - c010) - (c100 - c000));
      const float d1 = (c101 - c001) + fy * ((c111 - c011) - (c101 - c001));
      const float e0 = a10 - a00, e1 = a11 - a01;
      const float gx = (d0 + fz * (d1 - d0)) * P.inv_spacing.x;
      const float gy = (e0 + fz * (e1 - e0)) * P.inv_spacing.y;
      const float gz = (b1 - b0) * P.inv_spacing.z;
      const float s = ((b0 + fz * (b1 - b0)) - P.value_lo) * P.value_scale;
      const float t = std::fmin(std::fmax(s, 0.0f), 1.0f) * tf_max;
      const int ti = std::min(int(t), P.tf_size - 2);
      const float tw = t - float(ti);
      const float* lo = tf + 4 * ti;  // entries ti and ti + 1: (r, g, b, tau)
      const float* hi = lo + 4;
      const float along = std::fabs(gx * R.dx[k] + gy * R.dy[k] + gz * R.dz[k]) * P.value_scale;
      const float tau = lo[3] + tw * (hi[3] - lo[3]);
      const float alpha = float(active) * (1.0f - std::exp(-tau * along * len));
      const float w = (1.0f - aa[k]) * alpha;
      ar[k] += w * (lo[0] + tw * (hi[0] - lo[0]));
      ag[k] += w * (lo[1] + tw * (hi[1] - lo[1]));
      ab[k] += w * (lo[2] + tw * (hi[2] - lo[2]));
      aa[k] += w;
    }
    if (live == 0) break;
    samples += std::uint64_t(live);
  }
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
