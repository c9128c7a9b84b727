#include "core/parallel_layers.hpp"

#include <algorithm>
#include <thread>
#include <vector>

namespace clrender::detail {

int layer_threads(int layers, std::size_t voxels) {
  if (voxels < (std::size_t(1) << 21)) return 1;
  return std::max(1, std::min<int>(layers, int(std::max(1u, std::thread::hardware_concurrency()))));
}

void for_layer_ranges(int layers, int threads, const std::function<void(int, int, int)>& fn) {
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    const int z0 = layers * t / threads, z1 = layers * (t + 1) / threads;
    if (t + 1 == threads) {
      fn(t, z0, z1);
    } else {
      pool.emplace_back(fn, t, z0, z1);
    }
  }
  for (std::thread& t : pool) t.join();
}

}  // namespace clrender::detail
