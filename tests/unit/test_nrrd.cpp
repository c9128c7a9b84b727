// The NRRD reader (host/io/nrrd_reader.cpp): every file is written by the
// test itself into a private temporary folder, by hand where the bytes
// matter (endianness, truncation, broken headers) and through teem where a
// real encoder is needed (gzip).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <teem/nrrd.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "volume_test_util.hpp"

#if defined(__SANITIZE_ADDRESS__)
// teem's gzip reader returns on a decoding error without closing its gzFile
// (about 35 KB each time, inside libteem); the truncated and corrupt gzip
// tests provoke exactly that. Only teem's own allocations are excused.
extern "C" const char* __lsan_default_suppressions() { return "leak:libteem.so\n"; }
#endif

namespace fs = std::filesystem;
using clrender::InputError;
using clrender::Volume;
using clrender::VoxelType;

using clrender::test::bytes_of;
using clrender::test::expect_input_error;
using clrender::test::read_file;
using clrender::test::read_with_log;
using clrender::test::TempDir;
using clrender::test::write_file;

namespace {

// A NRRD0004 header for a 3x2x2 volume; `extra` lines go before the blank
// line that ends the header.
std::string header(const std::string& type, const std::string& extra = "",
                   const std::string& sizes = "3 2 2", const std::string& dimension = "3") {
  return "NRRD0004\n# written by test_nrrd.cpp\ntype: " + type + "\ndimension: " + dimension +
         "\nsizes: " + sizes + "\n" + extra;
}

const glm::ivec3 kDims(3, 2, 2);

template <typename T>
void expect_values(const Volume& v, const std::vector<T>& values) {
  ASSERT_EQ(v.voxel_count(), values.size());
  std::size_t idx = 0;
  for (int k = 0; k < v.dims().z; ++k)
    for (int j = 0; j < v.dims().y; ++j)
      for (int i = 0; i < v.dims().x; ++i, ++idx)
        EXPECT_EQ(v.voxel(i, j, k), double(values[idx])) << "voxel " << i << "," << j << "," << k;
}

// Saves `values` through teem with the given encoding (teem's own writer is
// the most faithful source of gzip NRRDs).
template <typename T>
void save_with_teem(const std::string& path, std::vector<T>& values, int teem_type, glm::ivec3 dims,
                    const NrrdEncoding* encoding, bool detached = false) {
  ::Nrrd* n = nrrdNew();
  ASSERT_EQ(nrrdWrap_va(n, values.data(), teem_type, 3u, std::size_t(dims.x), std::size_t(dims.y),
                        std::size_t(dims.z)),
            0);
  nrrdAxisInfoSet_va(n, nrrdAxisInfoSpacing, 0.5, 1.0, 2.0);
  NrrdIoState* nio = nrrdIoStateNew();
  ASSERT_EQ(nrrdIoStateEncodingSet(nio, encoding), 0);
  if (detached) nrrdIoStateSet(nio, nrrdIoStateDetachedHeader, AIR_TRUE);
  const int rc = nrrdSave(path.c_str(), n, nio);
  if (rc) {
    char* err = biffGetDone(NRRD);
    ADD_FAILURE() << "teem could not save " << path << ": " << err;
    free(err);
  }
  nrrdIoStateNix(nio);
  nrrdNix(n);  // the data belongs to `values`
}

const std::vector<std::uint16_t> kUint16Values = {0,    1,    2,    255,   256,   257,
                                                  1000, 4095, 4096, 32767, 32768, 65535};

}  // namespace

// --- Types and byte orders -------------------------------------------------

TEST(Nrrd, ReadsAttachedRawLittleEndianUint16) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  write_file(path, header("uint16", "encoding: raw\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false));
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.dims(), kDims);
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  EXPECT_EQ(v.spacing(), glm::dvec3(1.0));
  EXPECT_EQ(v.origin(), glm::dvec3(0.0));
  expect_values(v, kUint16Values);
  EXPECT_EQ(v.value_min(), 0.0);
  EXPECT_EQ(v.value_max(), 65535.0);
}

TEST(Nrrd, ReadsBigEndianInt16) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  const std::vector<std::int16_t> values = {-32768, -1000, -256, -1,   0,     1,
                                            2,      255,   256,  1000, 32766, 32767};
  write_file(path, header("short", "encoding: raw\nendian: big\n") + "\n" + bytes_of(values, true));
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.type(), VoxelType::Int16);
  expect_values(v, values);
}

TEST(Nrrd, ReadsFloat32) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  const std::vector<float> values = {-1.5f, 0.0f,  0.25f, 1e-7f, 3.25f,   100.0f,
                                     -1e6f, 7.75f, 2.0f,  0.5f,  -0.125f, 65504.0f};
  write_file(path,
             header("float", "encoding: raw\nendian: little\n") + "\n" + bytes_of(values, false));
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.type(), VoxelType::Float32);
  expect_values(v, values);
}

TEST(Nrrd, ReadsUint8WithoutEndianField) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  const std::vector<std::uint8_t> values = {0, 1, 2, 3, 4, 5, 100, 127, 128, 200, 254, 255};
  write_file(path, header("uchar", "encoding: raw\n") + "\n" + bytes_of(values, false));
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.type(), VoxelType::UInt8);
  expect_values(v, values);
}

TEST(Nrrd, ConvertsInt32ToFloat32) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  const std::vector<std::int32_t> values = {-70000, -1, 0, 1, 2, 3, 65536, 100000, 123456, 7, 8, 9};
  write_file(path, header("int32", "encoding: raw\nendian: big\n") + "\n" + bytes_of(values, true));
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.type(), VoxelType::Float32);
  expect_values(v, values);  // all exactly representable in float
}

TEST(Nrrd, ConvertsDoubleAndInt8ToFloat32) {
  TempDir dir;
  const std::vector<double> doubles = {-2.5, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 1e10};
  write_file(dir.file("d.nrrd"),
             header("double", "encoding: raw\nendian: little\n") + "\n" + bytes_of(doubles, false));
  const Volume d = clrender::read_nrrd(dir.file("d.nrrd"));
  EXPECT_EQ(d.type(), VoxelType::Float32);
  expect_values(d, doubles);

  const std::vector<std::int8_t> bytes = {-128, -1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 127};
  write_file(dir.file("b.nrrd"), header("int8", "encoding: raw\n") + "\n" + bytes_of(bytes, false));
  const Volume b = clrender::read_nrrd(dir.file("b.nrrd"));
  EXPECT_EQ(b.type(), VoxelType::Float32);
  expect_values(b, bytes);
}

TEST(Nrrd, RefusesNonFiniteValues) {
  TempDir dir;
  const std::string path = dir.file("nan.nrrd");
  std::vector<float> values(12, 1.0f);
  values[5] = std::numeric_limits<float>::quiet_NaN();
  write_file(path,
             header("float", "encoding: raw\nendian: little\n") + "\n" + bytes_of(values, false));
  expect_input_error([&] { clrender::read_nrrd(path); },
                     {path, "voxel 5 (x 2, y 1, z 0) = nan", "not finite"});
  // Policy: refused, never clamped; the first offending voxel is named.
  values[5] = 1.0f;
  values[9] = -std::numeric_limits<float>::infinity();
  write_file(path,
             header("float", "encoding: raw\nendian: little\n") + "\n" + bytes_of(values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "voxel 9 (x 0, y 1, z 1) = -inf"});
}

// --- Encodings and detached headers ----------------------------------------

TEST(Nrrd, ReadsGzipWrittenByTeem) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  std::vector<std::uint16_t> values = kUint16Values;
  save_with_teem(path, values, nrrdTypeUShort, kDims, nrrdEncodingGzip);
  ASSERT_NE(read_file(path).find("encoding: gzip"), std::string::npos);
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  EXPECT_EQ(v.spacing(), glm::dvec3(0.5, 1.0, 2.0));
  expect_values(v, kUint16Values);
}

TEST(Nrrd, ReadsDetachedHeaderWithRawDataFile) {
  TempDir dir;
  const std::string path = dir.file("vol.nhdr");
  // A header-relative data file name: teem resolves it against the header's
  // folder, not the working directory.
  write_file(path, header("ushort", "encoding: raw\nendian: big\ndata file: vol.raw\n"));
  write_file(dir.file("vol.raw"), bytes_of(kUint16Values, true));
  const Volume v = clrender::read_volume(path);
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  expect_values(v, kUint16Values);
}

// Raw data stored as it is goes straight into page-aligned voxel memory
// (one read, which a CPU device then uses in place), from wherever the
// data starts: after a header of odd length, after byte and line skips.
TEST(Nrrd, ReadsRawDataOnceIntoAlignedVoxelsAfterOddHeadersAndSkips) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  write_file(path, header("ushort", "encoding: raw\nendian: big\n#x\n") + "\n" +
                       bytes_of(kUint16Values, true));
  Volume v = clrender::read_nrrd(path);
  expect_values(v, kUint16Values);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.bytes().data()) % 4096, 0u);
  const std::string detached = dir.file("skip.nhdr");
  write_file(detached, header("ushort", "encoding: raw\nendian: little\nline skip: 1\n"
                                        "byte skip: 3\ndata file: skip.raw\n"));
  write_file(dir.file("skip.raw"), "a line\nxyz" + bytes_of(kUint16Values, false));
  v = clrender::read_volume(detached);
  expect_values(v, kUint16Values);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.bytes().data()) % 4096, 0u);
}

TEST(Nrrd, ReadsDetachedGzipWrittenByTeem) {
  TempDir dir;
  const std::string path = dir.file("vol.nhdr");
  std::vector<std::uint16_t> values = kUint16Values;
  save_with_teem(path, values, nrrdTypeUShort, kDims, nrrdEncodingGzip, /*detached=*/true);
  ASSERT_NE(read_file(path).find("data file:"), std::string::npos);
  expect_values(clrender::read_volume(path), kUint16Values);
}

TEST(Nrrd, RefusesDetachedHeaderWhoseDataFileIsMissing) {
  TempDir dir;
  const std::string path = dir.file("vol.nhdr");
  write_file(path, header("ushort", "encoding: raw\nendian: big\ndata file: nowhere.raw\n"));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read"});
}

// --- Geometry ----------------------------------------------------------------

TEST(Nrrd, UsesSpacings) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  write_file(path, header("uint16", "spacings: 0.5 1.25 3\nencoding: raw\nendian: little\n") +
                       "\n" + bytes_of(kUint16Values, false));
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.spacing(), glm::dvec3(0.5, 1.25, 3.0));
  EXPECT_EQ(v.origin(), glm::dvec3(0.0));
}

TEST(Nrrd, FlipsNegativeSpaceDirectionsIntoWorldAxes) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  // Negative directions (as in LPS scans) are still axis-aligned: no warning.
  write_file(path, header("uint16",
                          "space: left-posterior-superior\n"
                          "space directions: (-0.75,0,0) (0,0.5,0) (0,0,-2.5)\n"
                          "space origin: (10,-20.5,30)\n"
                          "encoding: raw\nendian: little\n") +
                       "\n" + bytes_of(kUint16Values, false));
  testing::internal::CaptureStderr();
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(v.spacing(), glm::dvec3(0.75, 0.5, 2.5));
  // Voxel (i, j, k) of the file sits at (10 - 0.75 i, -20.5 + 0.5 j, 30 - 2.5 k):
  // the volume starts at the file's last voxel along x and z.
  EXPECT_EQ(v.origin(), glm::dvec3(10.0 - 0.75 * 2, -20.5, 30.0 - 2.5 * 1));
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i)
        EXPECT_EQ(v.voxel(i, j, k), kUint16Values[(2 - i) + 3 * j + 6 * (1 - k)]);
}

TEST(Nrrd, WarnsOnceAndUsesLengthsForRotatedSpaceDirections) {
  TempDir dir;
  const std::string path = dir.file("rot.nrrd");
  write_file(path, header("uint16",
                          "space dimension: 3\n"
                          "space directions: (0.6,0.8,0) (-0.8,0.6,0) (0,0,2)\n"
                          "encoding: raw\nendian: little\n") +
                       "\n" + bytes_of(kUint16Values, false));
  const auto [v, warnings] =
      read_with_log([&](clrender::Log& log) { return clrender::read_nrrd(path, {&log}); });
  EXPECT_EQ(warnings, std::vector<std::string>{
                          path + ": warning: space directions: not axis-aligned; using the axes' "
                                 "lengths as spacing"});
  EXPECT_NEAR(v.spacing().x, 1.0, 1e-12);
  EXPECT_NEAR(v.spacing().y, 1.0, 1e-12);
  EXPECT_EQ(v.spacing().z, 2.0);
  EXPECT_EQ(v.origin(), glm::dvec3(0.0));  // no space origin given
}

TEST(Nrrd, AcceptsFourDimensionsWithLeadingAxisOfSizeOne) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  write_file(path, header("uint16", "spacings: nan 2 3 4\nencoding: raw\nendian: little\n",
                          "1 3 2 2", "4") +
                       "\n" + bytes_of(kUint16Values, false));
  const Volume v = clrender::read_nrrd(path);
  EXPECT_EQ(v.dims(), kDims);
  EXPECT_EQ(v.spacing(), glm::dvec3(2.0, 3.0, 4.0));
  expect_values(v, kUint16Values);
}

// --- Refused shapes ----------------------------------------------------------

TEST(Nrrd, RefusesTwoDimensionalFile) {
  TempDir dir;
  const std::string path = dir.file("slice.nrrd");
  write_file(path, header("uint16", "encoding: raw\nendian: little\n", "6 2", "2") + "\n" +
                       bytes_of(kUint16Values, false));
  expect_input_error([&] { clrender::read_nrrd(path); },
                     {path + ": dimension is 2 (need a 3-D scalar volume)"});
}

TEST(Nrrd, RefusesFourDimensionalVectorVolume) {
  TempDir dir;
  const std::string path = dir.file("vec.nrrd");
  std::vector<std::uint16_t> values(3 * 12, 7);
  write_file(path, header("uint16", "encoding: raw\nendian: little\n", "3 3 2 2", "4") + "\n" +
                       bytes_of(values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "dimension is 4"});
}

TEST(Nrrd, RefusesColorAxis) {
  TempDir dir;
  const std::string path = dir.file("rgb.nrrd");
  std::vector<std::uint8_t> values(3 * 2 * 2, 7);
  write_file(path, header("uchar", "kinds: RGB-color domain domain\nencoding: raw\n") + "\n" +
                       bytes_of(values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "kinds", "RGB-color"});
}

TEST(Nrrd, RefusesAxisWithOneVoxel) {
  TempDir dir;
  const std::string path = dir.file("flat.nrrd");
  std::vector<std::uint8_t> values(6, 7);
  write_file(path, header("uchar", "encoding: raw\n", "3 2 1") + "\n" + bytes_of(values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "dimension 2 is 1"});
}

TEST(Nrrd, RefusesAbsurdSizesBeforeReadingData) {
  TempDir dir;
  const std::string path = dir.file("huge.nrrd");
  write_file(path, header("uint16", "encoding: raw\nendian: little\n", "100000 100000 100000") +
                       "\n" + bytes_of(kUint16Values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "sizes", "GiB limit"});
}

TEST(Nrrd, RefusesNonPositiveSpacing) {
  TempDir dir;
  const std::string path = dir.file("neg.nrrd");
  write_file(path, header("uint16", "spacings: 1 -2 1\nencoding: raw\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "spacings", "axis 1"});
}

TEST(Nrrd, RefusesZeroAndInfiniteSpacing) {
  TempDir dir;
  const std::string path = dir.file("sp.nrrd");
  for (const char* bad : {"spacings: 0 1 1\n", "spacings: 1 1 inf\n", "spacings: 1 -inf 1\n"}) {
    SCOPED_TRACE(bad);
    write_file(path, header("uint16", std::string(bad) + "encoding: raw\nendian: little\n") + "\n" +
                         bytes_of(kUint16Values, false));
    expect_input_error([&] { clrender::read_nrrd(path); }, {path, "spacings: axis", "invalid"});
  }
  write_file(path, header("uint16",
                          "space: left-posterior-superior\nspace directions: (0,0,0) (0,1,0) "
                          "(0,0,1)\nencoding: raw\nendian: little\n") +
                       "\n" + bytes_of(kUint16Values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "space directions: axis 0"});
}

TEST(Nrrd, NanSpacingMeansUnknownAndWarns) {
  // NRRD writes "nan" for an axis whose spacing is unknown: 1 is used, aloud.
  TempDir dir;
  const std::string path = dir.file("nan.nrrd");
  write_file(path, header("uint16", "spacings: 2 nan 3\nencoding: raw\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false));
  const auto [v, warnings] =
      read_with_log([&](clrender::Log& log) { return clrender::read_nrrd(path, {&log}); });
  EXPECT_EQ(warnings, std::vector<std::string>{
                          path + ": warning: spacings: axis 1 is nan (unknown); using 1"});
  EXPECT_EQ(v.spacing(), glm::dvec3(2.0, 1.0, 3.0));
}

// --- Broken files ------------------------------------------------------------

TEST(Nrrd, RefusesTruncatedRawData) {
  TempDir dir;
  const std::string path = dir.file("short.nrrd");
  std::string data = bytes_of(kUint16Values, false);
  data.resize(data.size() - 3);
  write_file(path, header("uint16", "encoding: raw\nendian: little\n") + "\n" + data);
  expect_input_error(
      [&] { clrender::read_nrrd(path); },
      {path + ": cannot read raw data: truncated, 21 bytes where the header needs 24"});
}

TEST(Nrrd, RefusesHugeHeaderOverTinyRawDataBeforeAllocating) {
  TempDir dir;
  const std::string path = dir.file("liar.nrrd");
  // 2 GB by the header (under the size limit), 3 bytes in fact.
  write_file(path, header("uint16", "encoding: raw\nendian: little\n", "1000 1000 1000") + "\nabc");
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "truncated", "2000000000"});
}

TEST(Nrrd, WarnsAboutBytesAfterRawDataAndLoads) {
  TempDir dir;
  const std::string path = dir.file("extra.nrrd");
  write_file(path, header("uint16", "encoding: raw\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false) + "tail");
  const auto [v, warnings] =
      read_with_log([&](clrender::Log& log) { return clrender::read_nrrd(path, {&log}); });
  EXPECT_EQ(warnings,
            std::vector<std::string>{path + ": warning: 4 bytes after the voxel data are ignored"});
  expect_values(v, kUint16Values);
}

TEST(Nrrd, RefusesTruncatedDetachedRawData) {
  TempDir dir;
  const std::string path = dir.file("vol.nhdr");
  write_file(path, header("ushort", "encoding: raw\nendian: big\ndata file: vol.raw\n"));
  write_file(dir.file("vol.raw"), bytes_of(kUint16Values, true).substr(0, 10));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read raw data: truncated"});
}

TEST(Nrrd, RefusesTruncatedGzipData) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  // Enough varied voxels that the compressed stream is long enough to cut.
  const glm::ivec3 dims(16, 16, 16);
  std::vector<std::uint16_t> values(16 * 16 * 16);
  std::uint32_t state = 12345;
  for (auto& v : values) v = std::uint16_t((state = state * 1103515245u + 12345u) >> 16);
  save_with_teem(path, values, nrrdTypeUShort, dims, nrrdEncodingGzip);
  const std::string whole = read_file(path);
  const std::size_t data_start = whole.find("\n\n") + 2;
  ASSERT_GT(whole.size(), data_start + 100);
  // The untruncated file reads, so the failure below is the truncation's.
  EXPECT_NO_THROW(clrender::read_nrrd(path));
  // teem stops inflating once it has every voxel and never reads the 8-byte
  // gzip trailer (CRC and length), so only cuts into the payload itself can
  // be noticed; the last cut leaves the trailer and 24 payload bytes out.
  for (std::size_t keep : {std::size_t(0), std::size_t(5), (whole.size() - data_start) / 2,
                           whole.size() - data_start - 32}) {
    SCOPED_TRACE("compressed bytes kept: " + std::to_string(keep));
    write_file(path, whole.substr(0, data_start + keep));
    expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read"});
  }
}

TEST(Nrrd, RefusesGzipEncodingWhoseDataIsNotGzip) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  // Longer than the 24 bytes the header asks for, so it would load as raw.
  write_file(path, header("uint16", "encoding: gzip\nendian: little\n") + "\n" +
                       std::string("this is not a gzip stream at all, just text"));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "not a gzip stream"});
}

TEST(Nrrd, RefusesCorruptDeflateStream) {
  TempDir dir;
  const std::string path = dir.file("vol.nrrd");
  // A valid gzip member header followed by a deflate block of reserved type 3.
  std::string data("\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\x03", 10);
  data += std::string(64, '\xff');
  write_file(path, header("uint16", "encoding: gzip\nendian: little\n") + "\n" + data);
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read"});
}

TEST(Nrrd, RefusesUnknownEncoding) {
  TempDir dir;
  const std::string path = dir.file("enc.nrrd");
  write_file(path, header("uint16", "encoding: rot13\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read", "rot13"});
}

TEST(Nrrd, RefusesMissingEndianForMultiByteRaw) {
  TempDir dir;
  const std::string path = dir.file("noendian.nrrd");
  write_file(path, header("uint16", "encoding: raw\n") + "\n" + bytes_of(kUint16Values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read"});
}

TEST(Nrrd, RefusesHugeHeaderOverTinyEncodedDataBeforeAllocating) {
  // 2 GB of voxels by the header; a few bytes of gzip, hex or ascii cannot
  // hold them (deflate compresses at most 1032:1), so nothing is allocated.
  TempDir dir;
  const std::string path = dir.file("liar.nrrd");
  const std::string sizes = "1000 1000 1000";
  write_file(path, header("uint16", "encoding: gzip\nendian: little\n", sizes) + "\n" +
                       std::string("\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\x03\x01\x02", 12));
  expect_input_error([&] { clrender::read_nrrd(path); },
                     {path, "cannot read gzip data: truncated, 12 bytes", "at least 1937985"});
  write_file(path, header("uint16", "encoding: hex\nendian: little\n", sizes) + "\n00ff\n");
  expect_input_error([&] { clrender::read_nrrd(path); },
                     {path, "cannot read hex data: truncated", "at least 4000000000"});
  write_file(path, header("uint16", "encoding: ascii\n", sizes) + "\n1 2 3\n");
  expect_input_error([&] { clrender::read_nrrd(path); },
                     {path, "cannot read ASCII data: truncated", "at least 1000000000"});
}

TEST(Nrrd, RefusesDataFileThatIsNotARegularFile) {
  // A FIFO would block the reader for ever, /dev/zero never ends.
  TempDir dir;
  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string path = dir.file("vol.nhdr");
  for (const std::string& data : {fifo, std::string("/dev/zero")}) {
    for (const char* encoding : {"raw", "gzip", "ascii"}) {
      SCOPED_TRACE(data + " " + encoding);
      write_file(path, header("ushort", std::string("encoding: ") + encoding +
                                            "\nendian: little\ndata file: " + data + "\n"));
      expect_input_error([&] { clrender::read_nrrd(path); },
                         {path, "data file: '" + data + "' is not a regular file"});
    }
  }
  // Names from a list or a format are checked alike; a format teem would
  // hand to sprintf must hold exactly one %d.
  write_file(path, header("ushort", "encoding: raw\nendian: little\ndata file: LIST\n") + "\n" +
                       fifo + "\n");
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "is not a regular file"});
  write_file(dir.file("pipe1"), "");
  fs::remove(dir.file("pipe1"));
  ASSERT_EQ(::mkfifo(dir.file("pipe2").c_str(), 0600), 0);
  write_file(path, header("ushort", "encoding: raw\nendian: little\ndata file: pipe%d 1 2 1\n"));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "'pipe2' is not a regular file"});
  for (const char* format : {"v%s.raw", "v%d%d.raw", "v%n.raw", "v.raw"}) {
    SCOPED_TRACE(format);
    write_file(path, header("ushort", std::string("encoding: raw\nendian: little\ndata file: ") +
                                          format + " 1 2 1 2\n"));
    expect_input_error([&] { clrender::read_nrrd(path); }, {path, "exactly one %d"});
  }
}

TEST(Nrrd, RefusesKindsThatDisagreeWithSizesWithoutDoubleClose) {
  // Found by tests/fuzz/fuzz_nrrd: teem closed the attached header on this
  // failure and the reader closed it again (a double free under ASan).
  TempDir dir;
  const std::string path = dir.file("kinds.nrrd");
  write_file(path, std::string("NRRD0005\ntype: int\ndimension: 4\nsizes: 9 2 2 2\n"
                               "kinds: scalar domain domain domain\nencoding: raw\n"
                               "endian: little\n\n") +
                       std::string(9 * 8 * 4, '\1'));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read"});
  // The fuzzer's own input, kept as a seed in tests/fuzz/corpus/nrrd.
  const std::string seed =
      std::string(CLRENDER_SOURCE_DIR) + "/tests/fuzz/corpus/nrrd/regression_double_fclose.nrrd";
  const std::string copy = dir.file("seed.nrrd");
  fs::copy_file(seed, copy);
  expect_input_error([&] { clrender::read_nrrd(copy); }, {copy, "cannot read"});
}

TEST(Nrrd, RefusesUnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  TempDir dir;
  const std::string path = dir.file("locked.nrrd");
  write_file(path, header("uint16", "encoding: raw\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false));
  fs::permissions(path, fs::perms::none);
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read", "ermission"});
}

TEST(Nrrd, RefusesUnknownType) {
  TempDir dir;
  const std::string path = dir.file("type.nrrd");
  write_file(path, header("complex64", "encoding: raw\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false));
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read", "complex64"});
}

TEST(Nrrd, RefusesNonexistentPath) {
  TempDir dir;
  const std::string path = dir.file("missing.nrrd");
  expect_input_error([&] { clrender::read_nrrd(path); }, {path + ": cannot read"});
  expect_input_error([&] { clrender::read_volume(path); }, {path + ": cannot read"});
}

TEST(Nrrd, RefusesDirectory) {
  TempDir dir;
  const std::string path = dir.file("folder.nrrd");
  fs::create_directory(path);
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "directory"});
}

TEST(Nrrd, RefusesEmptyFile) {
  TempDir dir;
  const std::string path = dir.file("empty.nrrd");
  write_file(path, "");
  expect_input_error([&] { clrender::read_nrrd(path); }, {path, "empty"});
}

TEST(Nrrd, RefusesGarbageText) {
  TempDir dir;
  const std::string text = dir.file("text.nrrd");
  write_file(text, "hello, this is not a volume\nat all\n");
  expect_input_error([&] { clrender::read_nrrd(text); }, {text});

  // Numbers only: teem would read this as its plain-text format.
  const std::string numbers = dir.file("numbers.nrrd");
  write_file(numbers, "1 2 3\n4 5 6\n");
  expect_input_error([&] { clrender::read_nrrd(numbers); }, {numbers});

  const std::string binary = dir.file("binary.nrrd");
  std::string junk;
  for (int i = 0; i < 512; ++i) junk.push_back(char((i * 37 + 11) & 0xff));
  write_file(binary, junk);
  expect_input_error([&] { clrender::read_nrrd(binary); }, {binary});
}

TEST(Nrrd, RefusesGarbageHeaderFields) {
  TempDir dir;
  const std::string path = dir.file("bad.nrrd");
  for (const std::string& bad :
       {std::string("NRRD0004\ntype: uint16\ndimension: three\n"),
        std::string("NRRD0004\ntype: quaternion\ndimension: 3\n"),
        std::string("NRRD0004\ntype: uint16\ndimension: 3\nsizes: 3 x 2\n"),
        std::string("NRRD0004\nsizes: 3 2 2\n"),
        std::string("NRRD0004\ntype: uint16\ndimension: 3\n"
                    "sizes: 3 2 2\nspacings: 1 1\n")}) {
    SCOPED_TRACE(bad);
    write_file(path, bad + "encoding: raw\nendian: little\n\n" + bytes_of(kUint16Values, false));
    expect_input_error([&] { clrender::read_nrrd(path); }, {path, "cannot read"});
  }
}

// --- Dispatch ----------------------------------------------------------------

TEST(Nrrd, ReadVolumeDispatchesOnExtensionCaseInsensitively) {
  TempDir dir;
  const std::string path = dir.file("VOL.NRRD");
  write_file(path, header("uint16", "encoding: raw\nendian: little\n") + "\n" +
                       bytes_of(kUint16Values, false));
  expect_values(clrender::read_volume(path), kUint16Values);
}

TEST(Nrrd, ReadVolumeRefusesUnsupportedExtension) {
  TempDir dir;
  const std::string path = dir.file("vol.vtk");
  write_file(path, "# vtk DataFile Version 3.0\n");
  expect_input_error(
      [&] { clrender::read_volume(path); },
      {path + ": unsupported volume format '.vtk' (supported: .nrrd, .nhdr, .nii, .nii.gz"});
  const std::string bare = dir.file("volume");
  write_file(bare, "NRRD0004\n");
  expect_input_error([&] { clrender::read_volume(bare); }, {bare, "no extension"});
}
