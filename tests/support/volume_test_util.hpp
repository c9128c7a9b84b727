#pragma once
// Helpers for tests that write volume files: a private temporary folder,
// bytes in either byte order, and the one-line InputError check.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <clrender/error.hpp>
#include <clrender/log.hpp>
#include <clrender/volume.hpp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

namespace clrender::test {

namespace fs = std::filesystem;

// A fresh folder per test, removed afterwards, so tests can run in parallel
// (ctest -j) without seeing each other's files.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ = fs::temp_directory_path() / ("clrender_io_" + std::to_string(::getpid()) + "_" +
                                         std::to_string(stamp) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Runs `read` with a collecting Log and returns its result with the warnings,
// each as the CLI prints it; fails the test if anything reached stderr.
template <typename Read>
std::pair<Volume, std::vector<std::string>> read_with_log(const Read& read) {
  Log log;
  testing::internal::CaptureStderr();
  Volume v = read(log);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "the library wrote to stderr";
  std::vector<std::string> lines;
  for (const LogMessage& m : log.messages()) lines.push_back(to_string(m));
  return {std::move(v), std::move(lines)};
}

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline bool host_is_little_endian() {
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

// The bytes of `values` in the requested byte order, whatever the host's.
template <typename T>
std::string bytes_of(const std::vector<T>& values, bool big_endian) {
  std::string out;
  for (const T& v : values) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian == host_is_little_endian()) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
  }
  return out;
}

// Expects `read` to throw one InputError whose single-line message contains
// every one of `parts`.
inline void expect_input_error(const std::function<void()>& read,
                               std::initializer_list<std::string> parts) {
  try {
    read();
    ADD_FAILURE() << "no exception thrown";
  } catch (const clrender::InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message is not one line: " << msg;
    for (const std::string& p : parts) {
      EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' missing from: " << msg;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

}  // namespace clrender::test
