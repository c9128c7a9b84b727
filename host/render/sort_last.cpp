#include <clrender/error.hpp>
#include <clrender/sort_last.hpp>
#include <algorithm>
#include <chrono>
#include <map>
#include <tuple>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <exception>
#include <iterator>
#include <mutex>
#include <thread>

#include "render/bricks.hpp"
#include "shared_types.h"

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
    // Ties go to z, then y: z-slabs are contiguous in memory (a CPU
    // device marches them in place).
    int axis = 2;
    for (int a = 1; a >= 0; --a) {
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
  std::vector<detail::PixelRect> rects;
  for (int b : plan.order) {
    rects.push_back(detail::brick_rect(volume, frame, bricks[std::size_t(b)], settings.width,
                                       settings.height));
  }
  for (int y = 0; y < settings.height; y += kPieceRows) {
    for (int x = 0; x < settings.width; x += kPieceColumns) {
      SortLastPlan::Piece p;
      p.x0 = x;
      p.y0 = y;
      p.x1 = std::min(settings.width, x + kPieceColumns);
      p.y1 = std::min(settings.height, y + kPieceRows);
      for (std::size_t k = 0; k < plan.order.size(); ++k) {
        const detail::PixelRect& r = rects[k];
        if (r.x0 < p.x1 && r.x1 > p.x0 && r.y0 < p.y1 && r.y1 > p.y0) {
          p.bricks.push_back(plan.order[k]);
        }
      }
      plan.pieces.push_back(std::move(p));
    }
  }
  return plan;
}

namespace {

// RayStates' constants are CLR_RAY_STATE_FIELDS' (kernels/shared_types.h).
#define CLR_RAY_KIND(slot, member, kind, fresh) CLR_RAY_KIND_##kind,
constexpr int kRayKinds[] = {CLR_RAY_STATE_FIELDS(CLR_RAY_KIND)};
#undef CLR_RAY_KIND
constexpr bool image_slots_lead() {
  for (std::size_t s = 0; s < std::size(kRayKinds); ++s) {
    const bool image = kRayKinds[s] == CLR_RAY_KIND_KEPT || kRayKinds[s] == CLR_RAY_KIND_OUT;
    if (image != (s < RayStates::kImageFloats)) return false;
  }
  return true;
}
static_assert(RayStates::kFloats == detail::CLR_RAY_FLOATS);
static_assert(detail::CLR_RAY_SLOTS <= 32, "a pixel's state is a fill pattern: 128 bytes at most");
static_assert(detail::CLR_RAY_RED == 0 && detail::CLR_RAY_GREEN == 1 && detail::CLR_RAY_BLUE == 2 &&
              detail::CLR_RAY_OPACITY == 3);
static_assert(RayStates::kDepth == detail::CLR_RAY_DEPTH);
static_assert(RayStates::kValue == detail::CLR_RAY_VALUE);
static_assert(image_slots_lead(), "the image's slots (KEPT, OUT) are the first kImageFloats");

// The float a slot of `kind` holds for `fresh` (BITS: an int's bits).
float fresh_float(int kind, float fresh) {
  if (kind != CLR_RAY_KIND_BITS) return fresh;
  const std::int32_t bits = std::int32_t(fresh);
  float f;
  std::memcpy(&f, &bits, sizeof(f));
  return f;
}

}  // namespace

RayStates fresh_ray_states(int width, const SortLastPlan::Piece& piece) {
  RayStates s;
  s.width = width;
  s.x0 = piece.x0;
  s.y0 = piece.y0;
  s.x1 = piece.x1;
  s.y1 = piece.y1;
  const std::size_t pixels =
      std::size_t(std::max(0, piece.x1 - piece.x0)) * std::size_t(std::max(0, piece.y1 - piece.y0));
  float fresh[RayStates::kFloats] = {};
#define CLR_RAY_FRESH(slot, member, kind, value) \
  fresh[detail::CLR_RAY_##slot] = fresh_float(CLR_RAY_KIND_##kind, value);
  CLR_RAY_STATE_FIELDS(CLR_RAY_FRESH)
#undef CLR_RAY_FRESH
  s.data.resize(pixels * RayStates::kFloats);
  for (std::size_t p = 0; p < pixels; ++p) {
    std::copy(fresh, fresh + RayStates::kFloats, &s.data[p * RayStates::kFloats]);
  }
  return s;
}

void store_ray_states(const RayStates& states, Image& image) {
  if (image.width != states.width || states.y1 > image.height || states.x1 > image.width) {
    throw Error("store_ray_states: the pixels do not fit the image");
  }
  const std::size_t n = std::size_t(image.width) * image.height;
  if (image.depth.size() != n) image.depth.assign(n, INFINITY);
  const int columns = states.x1 - states.x0;
  for (int y = states.y0; y < states.y1; ++y) {
    for (int x = states.x0; x < states.x1; ++x) {
      const std::size_t p = std::size_t(y) * image.width + x;
      const float* q = &states.data[(std::size_t(y - states.y0) * columns + (x - states.x0)) *
                                    RayStates::kFloats];
      std::memcpy(&image.rgba[4 * p], q, 4 * sizeof(float));
      image.depth[p] = q[RayStates::kDepth];
      if (!image.value.empty()) image.value[p] = q[RayStates::kValue];
    }
  }
}

std::uint64_t ray_samples(const RayStates& states) {
  std::uint64_t n = 0;
  for (std::size_t p = 0; p < states.data.size(); p += RayStates::kFloats) {
    std::uint32_t c;
    std::memcpy(&c, &states.data[p + detail::CLR_RAY_COUNT], sizeof(c));
    n += c;
  }
  return n;
}

namespace {

// A piece's chain cut into runs of one owner.
struct Run {
  int piece = 0, index = 0, owner = 0;
  std::vector<int> bricks;
};

std::vector<Run> chain_runs(const SortLastPlan& plan, int piece, const std::vector<int>& owner) {
  std::vector<Run> runs;
  for (int b : plan.pieces[std::size_t(piece)].bricks) {
    const int o = owner[std::size_t(b)];
    if (runs.empty() || runs.back().owner != o) runs.push_back({piece, int(runs.size()), o, {}});
    runs.back().bricks.push_back(b);
  }
  return runs;
}

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// The frame's rays between the threads of one process: a mailbox per
// message; a thread that fails wakes every waiting one.
class ThreadTransport final : public RayTransport {
 public:
  void begin_frame(int, std::vector<std::pair<RayMessage, RayStates>>) override {}

  RayStates receive(int, const RayMessage& m) override {
    std::unique_lock<std::mutex> lock(mutex_);
    const Key key = key_of(m);
    changed_.wait(lock, [&] { return failed_ || box_.count(key) > 0; });
    if (failed_) throw Error("sort-last: another device failed");
    RayStates s = std::move(box_[key]);
    box_.erase(key);
    return s;
  }

  void send(int, int, const RayMessage& m, RayStates states) override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      box_[key_of(m)] = std::move(states);
    }
    changed_.notify_all();
  }

  void end_frame(int) override {}

  void fail() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      failed_ = true;
    }
    changed_.notify_all();
  }

 private:
  using Key = std::tuple<int, int, bool>;
  static Key key_of(const RayMessage& m) { return {m.piece, m.run, m.finished}; }
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<Key, RayStates> box_;
  bool failed_ = false;
};

}  // namespace

Image sort_last_image(const RenderSettings& settings) {
  Image image(settings.width, settings.height);
  if (settings.blend != Blend::Composite) image.value.assign(image.rgba.size() / 4, NAN);
  image.depth.assign(image.rgba.size() / 4, INFINITY);
  return image;
}

SortLastTiming march_sort_last(Renderer& renderer, int me, const std::vector<int>& owner,
                               const SortLastPlan& plan, const Camera& camera,
                               const RenderSettings& settings, const RenderTuning& tuning,
                               RayTransport& transport, Image* image) {
  if (me == 0 && !image) throw Error("march_sort_last: participant 0 needs the image");
  SortLastTiming t;
  const int pieces = int(plan.pieces.size());
  // This participant's runs in order of (piece, run): the earliest
  // unfinished run of all participants can always go, so none waits for
  // ever. What it receives: the rays in front of each of its runs, and
  // (participant 0) each chain's finished rays.
  std::vector<Run> mine;
  std::vector<std::pair<RayMessage, RayStates>> incoming;
  std::vector<RayMessage> finished(static_cast<std::size_t>(pieces));  // participant 0's, by piece
  std::vector<bool> finished_here(std::size_t(pieces), false);
  std::vector<std::vector<Run>> chains(static_cast<std::size_t>(pieces));
  for (int j = 0; j < pieces; ++j) {
    const std::vector<Run>& runs = chains[std::size_t(j)] = chain_runs(plan, j, owner);
    for (const Run& r : runs) {
      if (r.owner != me) continue;
      if (r.index > 0) {
        incoming.push_back({{j, r.index - 1, runs[std::size_t(r.index) - 1].owner, false},
                            fresh_ray_states(plan.width, plan.pieces[std::size_t(j)])});
      }
      mine.push_back(r);
    }
    if (me == 0 && !runs.empty()) {
      const Run& last = runs.back();
      finished[std::size_t(j)] = {j, last.index, last.owner, true};
      finished_here[std::size_t(j)] = last.owner == 0;
      if (last.owner != 0) {
        incoming.push_back({finished[std::size_t(j)],
                            fresh_ray_states(plan.width, plan.pieces[std::size_t(j)])});
      }
    }
  }
  std::vector<int> owned;
  for (std::size_t b = 0; b < owner.size(); ++b) {
    if (owner[b] == me) owned.push_back(int(b));
  }
  if (!mine.empty()) renderer.begin_march(camera, settings, tuning, owned);
  transport.begin_frame(me, std::move(incoming));
  for (const Run& r : mine) {
    const SortLastPlan::Piece& piece = plan.pieces[std::size_t(r.piece)];
    RayStates s;
    if (r.index == 0) {
      s = fresh_ray_states(plan.width, piece);
    } else {
      const std::vector<Run>& runs = chains[std::size_t(r.piece)];
      const Clock::time_point w = Clock::now();
      s = transport.receive(me, {r.piece, r.index - 1, runs[std::size_t(r.index) - 1].owner, false});
      t.wait_ms += ms_since(w);
    }
    const Clock::time_point m = Clock::now();
    renderer.march(s, r.bricks);
    t.march_ms += ms_since(m);
    t.kernel_ms += renderer.last_stats().kernel_ms;
    t.samples += renderer.last_stats().samples;
    const std::vector<Run>& runs = chains[std::size_t(r.piece)];
    const bool last = r.index + 1 == int(runs.size());
    if (last && me == 0) {
      store_ray_states(s, *image);
    } else if (last) {
      t.bytes_sent += s.data.size() / RayStates::kFloats * RayStates::kImageFloats * sizeof(float);
      transport.send(me, 0, {r.piece, r.index, me, true}, std::move(s));
    } else {
      t.bytes_sent += s.data.size() * sizeof(float);
      transport.send(me, runs[std::size_t(r.index) + 1].owner, {r.piece, r.index, me, false},
                     std::move(s));
    }
  }
  if (me == 0) {
    // Every piece's final rays: from its chain's last participant, or none
    // met any brick (misses, as the image already is).
    for (int j = 0; j < pieces; ++j) {
      if (plan.pieces[std::size_t(j)].bricks.empty() || finished_here[std::size_t(j)]) continue;
      const Clock::time_point w = Clock::now();
      store_ray_states(transport.receive(me, finished[std::size_t(j)]), *image);
      t.wait_ms += ms_since(w);
    }
  }
  transport.end_frame(me);
  return t;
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
  Image image = sort_last_image(settings);
  ThreadTransport transport;
  std::mutex mutex;
  std::exception_ptr failure;
  std::vector<SortLastTiming> each(renderers.size());
  const auto work = [&](std::size_t k) {
    try {
      each[k] = march_sort_last(*renderers[k], int(k), owner, plan, camera, settings, tuning,
                                transport, k == 0 ? &image : nullptr);
    } catch (...) {
      {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
      }
      transport.fail();
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t k = 1; k < renderers.size(); ++k) threads.emplace_back(work, k);
  work(0);
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  if (stats) {
    *stats = RenderStats();
    stats->bricks = grid;
    for (const SortLastTiming& e : each) {
      stats->kernel_ms += e.kernel_ms;
      stats->samples += e.samples;
    }
  }
  return image;
}

MultiDeviceRenderer::MultiDeviceRenderer(const std::vector<Device*>& devices) {
  if (devices.empty() || std::find(devices.begin(), devices.end(), nullptr) != devices.end()) {
    throw Error("MultiDeviceRenderer: no device");
  }
  for (Device* d : devices) renderers_.push_back(std::make_unique<Renderer>(*d));
}

MultiDeviceRenderer::~MultiDeviceRenderer() = default;
MultiDeviceRenderer::MultiDeviceRenderer(MultiDeviceRenderer&&) noexcept = default;
MultiDeviceRenderer& MultiDeviceRenderer::operator=(MultiDeviceRenderer&&) noexcept = default;

void MultiDeviceRenderer::set_volume(const Volume& volume) {
  for (auto& r : renderers_) r->set_volume(volume);
}

void MultiDeviceRenderer::set_transfer_function(const TransferFunction& tf) {
  for (auto& r : renderers_) r->set_transfer_function(tf);
}

const RenderStats& MultiDeviceRenderer::last_stats() const { return stats_; }

Image MultiDeviceRenderer::render(const Camera& camera, const RenderSettings& settings,
                                  const RenderTuning& tuning) {
  Renderer& first = *renderers_[0];
  if (renderers_.size() == 1) {
    Image image = first.render(camera, settings, tuning);
    stats_ = first.last_stats();
    return image;
  }
  if (!first.volume()) throw Error("Renderer::render: no volume set");
  std::vector<Renderer*> all;
  for (auto& r : renderers_) all.push_back(r.get());
  RenderTuning t = tuning;
  if (t.bricks == glm::ivec3(1)) t.bricks = sort_last_grid(first.volume()->dims(), int(all.size()));
  const std::size_t bricks = std::size_t(t.bricks.x) * t.bricks.y * t.bricks.z;
  std::vector<int> owner(bricks);
  for (std::size_t b = 0; b < bricks; ++b) owner[b] = int(b * all.size() / bricks);
  RenderStats stats;
  Image image = render_sort_last(all, owner, camera, settings, t, &stats);
  stats.table_ms = first.last_stats().table_ms;
  stats.table_rebuilt = first.last_stats().table_rebuilt;
  stats_ = stats;
  return image;
}

}  // namespace clrender
