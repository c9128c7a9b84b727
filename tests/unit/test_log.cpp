// The log sink (include/clrender/log.hpp): readers' warnings reach the Log
// they are given, or the process-wide callback, and never stderr; so do the
// kernel build logs of CLRENDER_BUILD_LOG; and warnings on some threads never
// disturb MetaImage reads on others (the MetaIO reader of before captured
// std::cerr while it read).
#include <gtest/gtest.h>

#include <atomic>
#include <clrender/io.hpp>
#include <clrender/log.hpp>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cl/device_impl.hpp"
#include "cl/program_cache.hpp"
#include "device_fixture.hpp"
#include "volume_test_util.hpp"

using namespace clrender;
using namespace clrender::test;

namespace {

// A 3x2x2 uint16 NRRD with `extra` header lines, and `tail` after its data.
std::string nrrd_file(const std::string& extra, const std::string& tail = "") {
  std::vector<std::uint16_t> values(12);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::uint16_t(100 + i);
  return "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 3 2 2\nencoding: raw\nendian: little\n" +
         extra + "\n" + bytes_of(values, false) + tail;
}

// An n^3 uint16 MetaImage whose voxel (i, j, k) holds (i + 3j + 7k + seed) mod 65536.
std::string mha_file(int n, int seed) {
  std::vector<std::uint16_t> values;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) values.push_back(std::uint16_t(i + 3 * j + 7 * k + seed));
  const std::string d = std::to_string(n);
  return "ObjectType = Image\nNDims = 3\nDimSize = " + d + " " + d + " " + d +
         "\nElementType = MET_USHORT\nBinaryDataByteOrderMSB = False\nElementDataFile = LOCAL\n" +
         bytes_of(values, false);
}

// A NRRD with two warnings: an unknown spacing and trailing bytes.
const char* const kNanSpacing = "spacings: 2 nan 3\n";
const char* const kTail = "tail";

// Restores the default (no process-wide callback) when a test ends.
struct ResetLogCallback {
  ~ResetLogCallback() { set_log_callback(nullptr); }
};

// Sets an environment variable for a test's lifetime, then restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) saved_ = old;
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (saved_) {
      setenv(name_, saved_->c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> saved_;
};

}  // namespace

TEST(Log, ReaderWarningsReachTheGivenLogNotStderr) {
  TempDir dir;
  const std::string path = dir.file("w.nrrd");
  write_file(path, nrrd_file(kNanSpacing, kTail));
  Log log;
  testing::internal::CaptureStderr();
  const Volume v = read_volume(path, {&log});
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  const std::vector<LogMessage> got = log.messages();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].source, path);
  EXPECT_EQ(got[0].text, "spacings: axis 1 is nan (unknown); using 1");
  EXPECT_EQ(got[1].source, path);
  EXPECT_EQ(got[1].text, "4 bytes after the voxel data are ignored");
  EXPECT_EQ(to_string(got[1]), path + ": warning: 4 bytes after the voxel data are ignored");
  EXPECT_EQ(v.spacing(), glm::dvec3(2.0, 1.0, 3.0));
}

TEST(Log, WarningsOfAReadThatFailsLaterStillArrive) {
  // The warning comes from the header (pass 1); teem fails on the data (pass 2).
  TempDir dir;
  const std::string path = dir.file("bad.nrrd");
  write_file(
      path, "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 3 2 2\nencoding: gzip\nendian: little\n" +
                std::string(kNanSpacing) + "\n\x1f\x8b\x08" + std::string(40, 'x'));
  Log log;
  testing::internal::CaptureStderr();
  expect_input_error([&] { read_nrrd(path, {&log}); }, {path, "cannot read gzip data"});
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  const std::vector<LogMessage> got = log.messages();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].text, "spacings: axis 1 is nan (unknown); using 1");
}

TEST(Log, ALogWithACallbackForwardsInsteadOfCollecting) {
  TempDir dir;
  const std::string path = dir.file("w.nrrd");
  write_file(path, nrrd_file("", kTail));
  std::vector<std::string> forwarded;
  Log log([&](const LogMessage& m) { forwarded.push_back(to_string(m)); });
  read_nrrd(path, {&log});
  EXPECT_EQ(forwarded,
            std::vector<std::string>{path + ": warning: 4 bytes after the voxel data are ignored"});
  EXPECT_TRUE(log.messages().empty());
}

TEST(Log, CallsWithoutALogWarnThroughTheProcessCallbackOrNowhere) {
  const ResetLogCallback reset;
  TempDir dir;
  const std::string path = dir.file("w.nrrd");
  write_file(path, nrrd_file(kNanSpacing));
  std::vector<LogMessage> seen;
  set_log_callback([&](const LogMessage& m) { seen.push_back(m); });
  testing::internal::CaptureStderr();
  read_volume(path);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].text, "spacings: axis 1 is nan (unknown); using 1");
  // A given Log wins over the process callback.
  Log log;
  read_volume(path, {&log});
  EXPECT_EQ(seen.size(), 1u);
  EXPECT_EQ(log.messages().size(), 1u);
  // Without either, the warning is dropped: still nothing on stderr.
  set_log_callback(nullptr);
  read_volume(path);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(seen.size(), 1u);
}

// `text` less the lines "N warning(s) generated." that PoCL's compiler
// itself prints on stderr (not clrender: it does so without CLRENDER_BUILD_LOG).
static std::string without_compiler_counts(const std::string& text) {
  static const std::regex count("[0-9]+ warnings? generated\\.");
  std::istringstream in(text);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    if (!std::regex_match(line, count)) out += line + "\n";
  }
  return out;
}

// CLRENDER_BUILD_LOG: the compiler's log of a successful build goes to the
// process-wide callback, a line per message, and nothing to stderr. The
// kernel, from CLRENDER_KERNEL_DIR, has a #warning, so its log is not empty;
// a fresh ProgramCache builds it (the device's own cache may hold programs).
TEST(Log, KernelBuildLogReachesTheProcessCallbackNotStderr) {
  const ResetLogCallback reset;
  TempDir dir;
  write_file(dir.file("log_test.cl"),
             "#warning clrender log test\n__kernel void fill(__global int* out) { out[0] = 1; }\n");
  const ScopedEnv kernels("CLRENDER_KERNEL_DIR", dir.path().string());
  const ScopedEnv show("CLRENDER_BUILD_LOG", "1");
  std::vector<LogMessage> seen;
  set_log_callback([&](const LogMessage& m) { seen.push_back(m); });
  detail::DeviceImpl& device = test::shared_device().impl();
  detail::ProgramCache cache(device.context, device.device);
  testing::internal::CaptureStderr();
  cache.get("log_test.cl", "-DLOG_TEST=1");
  EXPECT_EQ(without_compiler_counts(testing::internal::GetCapturedStderr()), "");
  ASSERT_GE(seen.size(), 2u) << "no build log line";
  EXPECT_EQ(seen[0].source, "log_test.cl");
  EXPECT_NE(seen[0].text.find("build log with options '"), std::string::npos) << seen[0].text;
  EXPECT_NE(seen[0].text.find("-DLOG_TEST=1"), std::string::npos) << seen[0].text;
  bool warning_seen = false;
  for (const LogMessage& m : seen) {
    EXPECT_EQ(m.source, "log_test.cl");
    EXPECT_EQ(m.text.find('\n'), std::string::npos) << "a message is one line: " << m.text;
    warning_seen = warning_seen || m.text.find("clrender log test") != std::string::npos;
  }
  EXPECT_TRUE(warning_seen) << "the #warning is not in the log";
  // Without CLRENDER_BUILD_LOG, nothing.
  unsetenv("CLRENDER_BUILD_LOG");
  seen.clear();
  detail::ProgramCache quiet(device.context, device.device);
  quiet.get("log_test.cl", "");
  EXPECT_TRUE(seen.empty());
}

// Before the log sink, NRRD warnings went to std::cerr, and a MetaImage read
// on another thread that had std::cerr captured at that moment failed with
// the warning as its error (and the warning was lost). Every read here must
// succeed with its own data, and every warning must arrive once. Threads use
// both a shared Log and the process-wide callback.
TEST(ReaderConcurrency, MetaImageAndWarningNrrdReadsOnManyThreadsAllSucceed) {
  const ResetLogCallback reset;
  constexpr int kThreads = 8, kReadsPerThread = 50, kMetaN = 24;
  TempDir dir;
  const std::string nrrd = dir.file("w.nrrd");
  write_file(nrrd, nrrd_file(kNanSpacing, kTail));
  std::vector<std::string> mha;
  for (int t = 0; t < kThreads; ++t) {
    mha.push_back(dir.file("m" + std::to_string(t) + ".mha"));
    write_file(mha.back(), mha_file(kMetaN, t));
  }
  Log shared;
  std::atomic<int> through_callback{0}, wrong_source{0};
  set_log_callback([&](const LogMessage& m) {
    ++through_callback;
    if (m.source != nrrd) ++wrong_source;
  });

  // Per thread: the first error, how many reads failed or gave wrong data.
  std::vector<std::string> first_error(kThreads);
  std::vector<int> failed(kThreads, 0), bad_data(kThreads, 0), nrrd_reads(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int r = 0; r < kReadsPerThread; ++r) {
        try {
          if ((r + t) % 2 == 0) {
            const Volume v = read_volume(mha[std::size_t(t)]);
            const int i = r % kMetaN, j = (r * 5) % kMetaN, k = (r * 11) % kMetaN;
            if (v.dims() != glm::ivec3(kMetaN) ||
                v.voxel(i, j, k) != double(std::uint16_t(i + 3 * j + 7 * k + t))) {
              ++bad_data[std::size_t(t)];
            }
          } else {
            ++nrrd_reads[std::size_t(t)];
            const Volume v = t % 2 ? read_volume(nrrd, {&shared}) : read_volume(nrrd);
            if (v.spacing() != glm::dvec3(2.0, 1.0, 3.0) || v.voxel(2, 1, 1) != 111.0) {
              ++bad_data[std::size_t(t)];
            }
          }
        } catch (const std::exception& e) {
          if (failed[std::size_t(t)]++ == 0) first_error[std::size_t(t)] = e.what();
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();

  int shared_reads = 0, callback_reads = 0;
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(failed[std::size_t(t)], 0)
        << "thread " << t << ", first: " << first_error[std::size_t(t)];
    EXPECT_EQ(bad_data[std::size_t(t)], 0) << "thread " << t;
    (t % 2 ? shared_reads : callback_reads) += nrrd_reads[std::size_t(t)];
  }
  ASSERT_EQ(shared_reads + callback_reads, kThreads * kReadsPerThread / 2);
  // Two warnings per NRRD read, each in the sink its read was given.
  const std::vector<LogMessage> got = shared.messages();
  EXPECT_EQ(got.size(), std::size_t(2 * shared_reads));
  for (const LogMessage& m : got) EXPECT_EQ(m.source, nrrd);
  EXPECT_EQ(through_callback.load(), 2 * callback_reads);
  EXPECT_EQ(wrong_source.load(), 0);
}
