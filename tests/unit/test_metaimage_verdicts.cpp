// Every MetaImage fuzz seed and regression input keeps the verdict it had
// when ITK's MetaIO read MetaImage files: tests/data/metaimage_seed_verdicts.tsv
// holds, per file of tests/fuzz/corpus/metaimage/, "refused" or the volume
// that reader gave (dims, voxel type, spacing, origin, FNV-1a of the voxel
// bytes), recorded by tools/metaimage_parity (the MetaIO reader against
// clrender's own, in the commit before MetaIO was removed). A seed added
// since records the verdict of the reader that found it. Five were added
// with the switch, from a 3-minute hunt whose 338 inputs both readers
// judged (329 alike): where the new reader differs from MetaIO on purpose.
// MetaIO accepted a truncated zlib stream (regression_compressed_truncated),
// one holding more than DimSize (..._longer_than_dims), ASCII values that
// are not numbers or do not fit the element type (regression_ascii_*: it
// cast them, undefined behaviour), all refused now; and it refused a LOCAL
// compressed stream without CompressedDataSize, reading the header as
// compressed data (compressed_local_without_size), which reads now.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace {

const std::string kSeeds = std::string(CLRENDER_SOURCE_DIR) + "/tests/fuzz/corpus/metaimage";
const std::string kTable = std::string(CLRENDER_TEST_DATA_DIR) + "/metaimage_seed_verdicts.tsv";

// The same summary as tools/metaimage_parity's.
std::string verdict(const std::string& path) {
  try {
    const clrender::Volume v = clrender::read_metaimage(path);
    std::uint64_t h = 1469598103934665603ull;
    for (std::byte b : v.bytes()) h = (h ^ std::uint64_t(b)) * 1099511628211ull;
    char text[512];
    std::snprintf(
        text, sizeof text,
        "ok %dx%dx%d type%d spacing %.17g,%.17g,%.17g origin %.17g,%.17g,%.17g fnv %016llx",
        v.dims().x, v.dims().y, v.dims().z, int(v.type()), v.spacing().x, v.spacing().y,
        v.spacing().z, v.origin().x, v.origin().y, v.origin().z,
        static_cast<unsigned long long>(h));
    return text;
  } catch (const clrender::Error&) {
    return "refused";
  }
}

TEST(MetaImageVerdicts, EverySeedKeepsTheVerdictRecordedForIt) {
  std::map<std::string, std::string> table;
  std::ifstream in(kTable);
  ASSERT_TRUE(in) << kTable;
  for (std::string line; std::getline(in, line);) {
    const std::size_t tab = line.find('\t');
    if (tab != std::string::npos) table[line.substr(0, tab)] = line.substr(tab + 1);
  }
  int checked = 0, accepted = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kSeeds)) {
    const std::string name = entry.path().filename().string();
    const auto found = table.find(name);
    ASSERT_NE(found, table.end()) << name << " has no verdict in " << kTable;
    EXPECT_EQ(verdict(entry.path().string()), found->second) << name;
    ++checked;
    accepted += found->second != "refused";
  }
  EXPECT_EQ(std::size_t(checked), table.size()) << "the table names seeds that are gone";
  // Both kinds are there, so the check can fail either way.
  EXPECT_GE(accepted, 4);
  EXPECT_GE(checked - accepted, 10);
}

}  // namespace
