#pragma once
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "cl/cl_bindings.hpp"

namespace clrender::detail {

/// Builds programs from the embedded kernel sources (or, when the
/// environment variable CLRENDER_KERNEL_DIR names a folder, from the files
/// there, for kernel development without rebuilding) and caches them by
/// (file, build options). Thread-safe: renderers on several threads may share
/// one Device and so one cache; a program is built once, by the first caller.
class ProgramCache {
 public:
  ProgramCache(cl::Context context, cl::Device device)
      : context_(std::move(context)), device_(std::move(device)) {}

  const cl::Program& get(const std::string& file, const std::string& options);

  /// The source of `file` with its #include "..." lines resolved, marked with
  /// #line so build logs point at the real files.
  static std::string flattened_source(const std::string& file);

 private:
  cl::Context context_;
  cl::Device device_;
  std::mutex mutex_;  // guards programs_ (entries, once made, never move)
  std::map<std::pair<std::string, std::string>, cl::Program> programs_;
};

}  // namespace clrender::detail
