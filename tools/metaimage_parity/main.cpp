// Old (ITK's MetaIO) against new (clrender's own parser) MetaImage verdicts
// on the same inputs: for each file, whether each reader accepts it and, if
// so, the volume it gives (dims, type, spacing, origin and a hash of the
// voxels). Run by tools/metaimage_parity/run.sh before MetaIO was removed;
// `--record TABLE` writes the old reader's verdicts for
// tests/unit/test_metaimage_verdicts.cpp.
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace clrender {
Volume read_metaimage_metaio(const std::string& path, const ReadOptions& options);
}

namespace {

std::string summary(const clrender::Volume& v) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::byte b : v.bytes()) h = (h ^ std::uint64_t(b)) * 1099511628211ull;
  char text[512];
  std::snprintf(text, sizeof text,
                "ok %dx%dx%d type%d spacing %.17g,%.17g,%.17g origin %.17g,%.17g,%.17g fnv %016llx",
                v.dims().x, v.dims().y, v.dims().z, int(v.type()), v.spacing().x, v.spacing().y,
                v.spacing().z, v.origin().x, v.origin().y, v.origin().z, (unsigned long long)h);
  return text;
}

template <typename F>
std::string verdict(F read, const std::string& path, std::string* message) {
  clrender::Log log;
  try {
    const std::string s = summary(read(path, clrender::ReadOptions{&log}));
    *message = log.messages().empty() ? "" : "warning: " + log.messages()[0].text;
    return s;
  } catch (const clrender::Error& e) {
    *message = e.what();
    return "refused";
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string record;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--record" && i + 1 < argc) {
      record = argv[++i];
      continue;
    }
    if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a)) {
        if (e.is_regular_file()) files.push_back(e.path().string());
      }
    } else {
      files.push_back(a);
    }
  }
  std::sort(files.begin(), files.end());
  std::ofstream table;
  if (!record.empty()) table.open(record);
  int same = 0, differ = 0;
  for (const std::string& f : files) {
    std::string old_message, new_message;
    const std::string old_v = verdict(clrender::read_metaimage_metaio, f, &old_message);
    const std::string new_v =
        verdict([](const std::string& p,
                   const clrender::ReadOptions& o) { return clrender::read_metaimage(p, o); },
                f, &new_message);
    const bool match = old_v == new_v;
    (match ? same : differ)++;
    std::cout << (match ? "same   " : "DIFFER ") << f << "\n  old: " << old_v << "  " << old_message
              << "\n  new: " << new_v << "  " << new_message << "\n";
    if (table) table << std::filesystem::path(f).filename().string() << "\t" << old_v << "\n";
  }
  std::cout << same << " same, " << differ << " differ\n";
  return differ == 0 ? 0 : 1;
}
