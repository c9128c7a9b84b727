#include <clrender/error.hpp>
#include <clrender/sort_last.hpp>
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>

#include "render/bricks.hpp"

namespace clrender {

glm::ivec3 sort_last_grid(glm::ivec3 dims, int parts) {
  if (parts < 1) throw InputError("sort-last: " + std::to_string(parts) + " parts (at least 1)");
  std::vector<int> primes;
  for (int n = parts, p = 2; n > 1;) {
    if (p * p > n) {
      primes.push_back(n);
      break;
    }
    if (n % p == 0) {
      primes.push_back(p);
      n /= p;
    } else {
      ++p;
    }
  }
  std::sort(primes.rbegin(), primes.rend());
  glm::ivec3 grid(1);
  for (int p : primes) {
    int axis = 0;
    for (int a = 1; a < 3; ++a) {
      if (double(dims[a] - 1) / grid[a] > double(dims[axis] - 1) / grid[axis]) axis = a;
    }
    grid[axis] *= p;
  }
  for (int a = 0; a < 3; ++a) {
    if (grid[a] > dims[a] - 1) {
      throw InputError("sort-last: " + std::to_string(parts) + " bricks do not fit a " +
                       std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                       std::to_string(dims.z) + " volume (axis " + std::to_string(a) + " has " +
                       std::to_string(dims[a] - 1) + " cells for " + std::to_string(grid[a]) +
                       " bricks)");
    }
  }
  return grid;
}

VoxelBox sort_last_box(glm::ivec3 dims, glm::dvec3 spacing, const RenderSettings& settings,
                       glm::ivec3 grid, int brick) {
  const std::vector<detail::Brick> bricks =
      detail::split_bricks(dims, grid, detail::brick_ghost(spacing, settings));
  const detail::Brick& b = bricks.at(std::size_t(brick));
  constexpr int K = BlockRanges::kBlock;
  VoxelBox box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = b.origin[a] / K * K;
    const int last = std::min(dims[a] - 1, (b.origin[a] + b.dims[a] - 1 + K - 1) / K * K);
    box.dims[a] = last - box.lo[a] + 1;
  }
  return box;
}

int SortLastPlan::band_y1(int band) const { return std::min(height, (band + 1) * kBandRows); }

SortLastPlan plan_sort_last(const Volume& volume, const Camera& camera,
                            const RenderSettings& settings, glm::ivec3 grid) {
  SortLastPlan plan;
  plan.grid = grid;
  plan.width = settings.width;
  plan.height = settings.height;
  // The ghost layer changes no brick's owned cells, so none is needed here.
  const std::vector<detail::Brick> bricks = detail::split_bricks(volume.dims(), grid, 0);
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(),
                                        double(settings.width) / settings.height);
  plan.order = detail::frame_order(volume, frame, bricks, grid);
  plan.band_bricks.resize(std::size_t((settings.height + kBandRows - 1) / kBandRows));
  for (int b : plan.order) {
    const detail::PixelRect px =
        detail::brick_rect(volume, frame, bricks[std::size_t(b)], settings.width, settings.height);
    if (px.x1 <= px.x0 || px.y1 <= px.y0) continue;
    for (int j = 0; j < plan.bands(); ++j) {
      if (px.y0 < plan.band_y1(j) && px.y1 > plan.band_y0(j)) {
        plan.band_bricks[std::size_t(j)].push_back(b);
      }
    }
  }
  return plan;
}

RayStates fresh_ray_states(int width, int y0, int y1) {
  RayStates s;
  s.width = width;
  s.y0 = y0;
  s.y1 = y1;
  const std::size_t pixels = std::size_t(width) * std::size_t(std::max(0, y1 - y0));
  s.data.assign(pixels * RayStates::kFloats, 0.0f);
  for (std::size_t p = 0; p < pixels; ++p) {
    float* q = &s.data[p * RayStates::kFloats];
    q[9] = INFINITY;   // the depth crossing's position: none yet
    q[12] = NAN;       // the output value: a miss
    q[13] = INFINITY;  // the output depth
  }
  return s;
}

void store_ray_states(const RayStates& states, Image& image) {
  if (image.width != states.width || states.y1 > image.height) {
    throw Error("store_ray_states: rows do not fit the image");
  }
  const std::size_t n = std::size_t(image.width) * image.height;
  if (image.depth.size() != n) image.depth.assign(n, INFINITY);
  for (int y = states.y0; y < states.y1; ++y) {
    for (int x = 0; x < states.width; ++x) {
      const std::size_t p = std::size_t(y) * image.width + x;
      const float* q =
          &states.data[(std::size_t(y - states.y0) * states.width + x) * RayStates::kFloats];
      std::memcpy(&image.rgba[4 * p], q, 4 * sizeof(float));
      image.depth[p] = q[13];
      if (!image.value.empty()) image.value[p] = q[12];
    }
  }
}

std::uint64_t ray_samples(const RayStates& states) {
  std::uint64_t n = 0;
  for (std::size_t p = 0; p < states.data.size(); p += RayStates::kFloats) {
    std::uint32_t c;
    std::memcpy(&c, &states.data[p + RayStates::kCount], sizeof(c));
    n += c;
  }
  return n;
}

Image render_sort_last(const std::vector<Renderer*>& renderers, const std::vector<int>& owner,
                       const Camera& camera, const RenderSettings& settings,
                       const RenderTuning& tuning, RenderStats* stats) {
  const glm::ivec3 grid = tuning.bricks;
  const std::size_t brick_count = std::size_t(grid.x) * grid.y * grid.z;
  if (renderers.empty() || owner.size() != brick_count) {
    throw Error("render_sort_last: " + std::to_string(owner.size()) + " owners for " +
                std::to_string(brick_count) + " bricks");
  }
  for (int o : owner) {
    if (o < 0 || std::size_t(o) >= renderers.size()) {
      throw Error("render_sort_last: brick owner " + std::to_string(o) + " is not a renderer");
    }
  }
  // Every renderer holds the same volume; the first one's plans the frame.
  const Volume* volume = renderers[0]->volume();
  if (!volume) throw Error("render_sort_last: no volume set");
  const SortLastPlan plan = plan_sort_last(*volume, camera, settings, grid);
  std::vector<RayStates> bands;
  for (int j = 0; j < plan.bands(); ++j) {
    bands.push_back(fresh_ray_states(settings.width, plan.band_y0(j), plan.band_y1(j)));
  }
  // A band's chain: its bricks in order, cut into runs of one owner; run r
  // of band j waits until `done[j]` runs are. Each renderer takes its runs
  // in order of (band, run), so the earliest unfinished run can always go.
  struct Run {
    int band, index;
    std::vector<int> bricks;
  };
  std::vector<std::vector<Run>> runs(renderers.size());
  for (int j = 0; j < plan.bands(); ++j) {
    int index = 0, last = -1;
    for (int b : plan.band_bricks[std::size_t(j)]) {
      const int o = owner[std::size_t(b)];
      if (o != last) {
        runs[std::size_t(o)].push_back({j, index++, {}});
        last = o;
      }
      runs[std::size_t(o)].back().bricks.push_back(b);
    }
  }
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<int> done(std::size_t(plan.bands()), 0);
  std::exception_ptr failure;
  std::vector<RenderStats> each(renderers.size());
  const auto work = [&](std::size_t k) {
    try {
      for (Run& run : runs[k]) {
        {
          std::unique_lock<std::mutex> lock(mutex);
          changed.wait(lock, [&] { return failure || done[std::size_t(run.band)] == run.index; });
          if (failure) return;
        }
        renderers[k]->march(camera, settings, tuning, run.bricks, bands[std::size_t(run.band)]);
        each[k].kernel_ms += renderers[k]->last_stats().kernel_ms;
        each[k].samples += renderers[k]->last_stats().samples;
        {
          const std::lock_guard<std::mutex> lock(mutex);
          ++done[std::size_t(run.band)];
        }
        changed.notify_all();
      }
    } catch (...) {
      {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
      }
      changed.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t k = 1; k < renderers.size(); ++k) threads.emplace_back(work, k);
  work(0);
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  Image image(settings.width, settings.height);
  if (settings.blend != Blend::Composite) image.value.assign(image.rgba.size() / 4, NAN);
  for (const RayStates& s : bands) store_ray_states(s, image);
  if (stats) {
    *stats = RenderStats();
    stats->bricks = grid;
    for (const RenderStats& e : each) {
      stats->kernel_ms += e.kernel_ms;
      stats->samples += e.samples;
    }
  }
  return image;
}

}  // namespace clrender
