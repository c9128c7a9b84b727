// DICOM through GDCM (host/io/dicom_reader.cpp) on small series: the input
// is cut at each "CLRDCM1\n" into at most four files of one folder, which
// is read as a series (the headers of all, then the pixels of the chosen
// series). Seeds: tests/fuzz/make_dicom_seeds.cpp.
//
// GDCM, which parses the files and decodes the pixels, is not instrumented:
// the fuzzer's coverage feedback sees only clrender's code (the series,
// geometry and type logic), so it steers poorly through GDCM's parser and
// codecs, and AddressSanitizer sees GDCM's own reads and writes only where
// they go through intercepted calls (memcpy, malloc); a crash, a hang, an
// uncaught exception or a leak inside GDCM is still found.
#include <unistd.h>

#include <clrender/io.hpp>
#include <cstdio>
#include <filesystem>
#include <string>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  static const std::string dir = clrender::fuzz::work_dir() + "/series";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::string cut = "CLRDCM1\n";
  std::size_t start = 0;
  for (int part = 0; part < 4 && start <= input.size(); ++part) {
    std::size_t end = part == 3 ? std::string::npos : input.find(cut, start);
    if (end == std::string::npos) end = input.size();
    const std::string bytes = input.substr(start, end - start);
    std::FILE* f = std::fopen((dir + "/slice" + std::to_string(part) + ".dcm").c_str(), "wb");
    if (!f) std::abort();
    if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size())
      std::abort();
    std::fclose(f);
    if (end == input.size()) break;
    start = end + cut.size();
  }
  clrender::fuzz::expect_clean([&] { (void)clrender::read_volume(dir); });
  return 0;
}
