#include "core/voxel_memory.hpp"

#include <algorithm>
#include <cstdlib>

#include <sys/mman.h>

namespace clrender::detail {

std::shared_ptr<std::byte> allocate_voxel_memory(std::size_t bytes) {
  constexpr std::size_t kPage = 4096;
  constexpr std::size_t kHugePage = std::size_t(2) << 20;
  // From 2 MiB on, huge-page aligned and advised as such: a ray crosses a
  // new z-slice every voxel or so, which with 4 KiB pages is a TLB miss a
  // sample in volumes of 1024^2 slices (a 1024^3 uint16 volume marched
  // about 8 % faster with huge pages). The advice is only a hint: where
  // transparent huge pages are off it does nothing.
  const std::size_t align = bytes >= kHugePage ? kHugePage : kPage;
  const std::size_t rounded = (std::max<std::size_t>(bytes, 1) + align - 1) / align * align;
  void* p = std::aligned_alloc(align, rounded);
  if (!p) return nullptr;
#ifdef MADV_HUGEPAGE
  if (align == kHugePage) ::madvise(p, rounded, MADV_HUGEPAGE);
#endif
  return std::shared_ptr<std::byte>(static_cast<std::byte*>(p), [](std::byte* q) { std::free(q); });
}

}  // namespace clrender::detail
