#include "core/voxel_memory.hpp"

#include <algorithm>
#include <cstdlib>

namespace clrender::detail {

std::shared_ptr<std::byte> allocate_voxel_memory(std::size_t bytes) {
  constexpr std::size_t kPage = 4096;
  const std::size_t rounded = (std::max<std::size_t>(bytes, 1) + kPage - 1) / kPage * kPage;
  void* p = std::aligned_alloc(kPage, rounded);
  if (!p) return nullptr;
  return std::shared_ptr<std::byte>(static_cast<std::byte*>(p), [](std::byte* q) { std::free(q); });
}

}  // namespace clrender::detail
