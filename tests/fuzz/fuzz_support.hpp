#pragma once
// Shared parts of the libFuzzer targets (tests/fuzz/fuzz_*.cpp). A target
// feeds the fuzzer's bytes to one parser; the parser may refuse them only by
// throwing clrender::Error (bad input). Anything else escaping -- another
// exception type, a crash, a sanitizer report, a hang -- is a finding.
//
// A file reader becomes a target in one line:
//
//   CLRENDER_FUZZ_FILE_READER(".nrrd", clrender::read_volume)
//
// which writes the input to a private temporary file with that extension and
// calls the reader on its path.
#include <unistd.h>

#include <clrender/error.hpp>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace clrender::fuzz {

/// Runs `parse` and swallows clrender::Error, the documented refusal.
template <typename F>
void expect_clean(F&& parse) {
  try {
    parse();
  } catch (const clrender::Error&) {
  }
}

/// A private folder for this fuzzing process, made once and reused.
inline const std::string& work_dir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/clrender_fuzz_XXXXXX";
    if (!::mkdtemp(pattern.data())) std::abort();
    return pattern;
  }();
  return dir;
}

/// Writes the input to work_dir()/input<extension> (replacing the last one)
/// and returns the path.
inline std::string write_input(const std::uint8_t* data, std::size_t size,
                               const std::string& extension) {
  const std::string path = work_dir() + "/input" + extension;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace clrender::fuzz

#define CLRENDER_FUZZ_FILE_READER(EXTENSION, READER)                                  \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { \
    const std::string path = clrender::fuzz::write_input(data, size, EXTENSION);      \
    clrender::fuzz::expect_clean([&] { (void)READER(path); });                        \
    return 0;                                                                         \
  }
