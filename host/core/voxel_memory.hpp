#pragma once
// Memory for voxels: page-aligned (2 MiB huge pages from 2 MiB on, where the
// system has transparent huge pages), so that a CPU device reads it in place
// (CL_MEM_USE_HOST_PTR, Renderer); not initialised (no zero-filling of
// gigabytes that a read is about to overwrite).
#include <cstddef>
#include <memory>

namespace clrender::detail {

/// `bytes` bytes, uninitialised, freed with the last shared_ptr; null when
/// the memory cannot be had.
std::shared_ptr<std::byte> allocate_voxel_memory(std::size_t bytes);

}  // namespace clrender::detail
