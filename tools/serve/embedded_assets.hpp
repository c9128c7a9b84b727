#pragma once
// The viewer's page (tools/serve/www), embedded at build time by
// cmake/embed_files.cmake as the kernels are.
#include <cstddef>
#include <vector>

namespace clrender::serve::assets {

struct EmbeddedFile {
  const char* name;  // file name without folder, e.g. "viewer.js"
  const char* data;
  std::size_t size;
};

const std::vector<EmbeddedFile>& embedded_www_files();

}  // namespace clrender::serve::assets
