#pragma once
// Kernel sources embedded at build time by cmake/embed_files.cmake.
#include <cstddef>
#include <vector>

namespace clrender::detail {

struct EmbeddedFile {
  const char* name;  // file name without folder, e.g. "raymarch.cl"
  const char* data;
  std::size_t size;
};

const std::vector<EmbeddedFile>& embedded_kernel_files();

}  // namespace clrender::detail
