// NIfTI-1 and NIfTI-2, MetaImage and raw readers (host/io/): files are
// written by the test itself, through niftilib (nifti2_io, which writes
// both NIfTI versions) and zlib where a real writer is needed
// (gzip, zlib, quaternions) and by hand where the bytes matter (byte order,
// truncation, broken headers, absurd sizes). MetaImage files that ITK's
// MetaIO wrote are among the fuzz seeds (test_metaimage_verdicts.cpp).
#include <gtest/gtest.h>
#include <nifti2_io.h>
#include <zlib.h>

#include <array>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "nifti_test_util.hpp"
#include "volume_test_util.hpp"

using clrender::ByteOrder;
using clrender::RawLayout;
using clrender::SampleType;
using clrender::Volume;
using clrender::VoxelType;
using clrender::test::bytes_of;
using clrender::test::expect_input_error;
using clrender::test::NiftiPtr;
using clrender::test::read_file;
using clrender::test::read_with_log;
using clrender::test::TempDir;
using clrender::test::write_file;
using clrender::test::write_nifti;

namespace {

constexpr int kNx = 4, kNy = 3, kNz = 2;
constexpr std::size_t kCount = kNx * kNy * kNz;

// A value per file voxel that tells every voxel apart.
double pattern(int i, int j, int k) { return i + 10 * j + 100 * k; }

template <typename T>
std::vector<T> pattern_values() {
  std::vector<T> v;
  for (int k = 0; k < kNz; ++k)
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i) v.push_back(T(pattern(i, j, k)));
  return v;
}

// Expects the volume to hold the pattern in file order, scaled.
void expect_pattern(const Volume& v, double slope = 1.0, double inter = 0.0) {
  ASSERT_EQ(v.dims(), glm::ivec3(kNx, kNy, kNz));
  for (int k = 0; k < kNz; ++k)
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i)
        ASSERT_EQ(v.voxel(i, j, k), float(slope * pattern(i, j, k) + inter)) << i << j << k;
}

// File axis i runs along world +y with step 2, j along world -x with step
// 1.5, k along world +z with step 3, from world (5, 6, 7): the volume must
// come out in world axes with the file's first j at the largest x.
void expect_permuted_and_flipped(const Volume& v) {
  ASSERT_EQ(v.dims(), glm::ivec3(kNy, kNx, kNz));
  EXPECT_EQ(v.spacing(), glm::dvec3(1.5, 2.0, 3.0));
  EXPECT_NEAR(v.origin().x, 5.0 - 1.5 * (kNy - 1), 1e-5);
  EXPECT_NEAR(v.origin().y, 6.0, 1e-5);
  EXPECT_NEAR(v.origin().z, 7.0, 1e-5);
  for (int K = 0; K < kNz; ++K)
    for (int J = 0; J < kNx; ++J)
      for (int I = 0; I < kNy; ++I) ASSERT_EQ(v.voxel(I, J, K), pattern(J, kNy - 1 - I, K));
}

// --- NIfTI, written through niftilib ---------------------------------------

template <typename T>
NiftiPtr new_nifti(int datatype, const std::vector<T>& values,
                   glm::vec3 pixdim = {0.5f, 1.f, 2.f}) {
  const std::int64_t dims[8] = {3, kNx, kNy, kNz, 1, 1, 1, 1};
  NiftiPtr n(nifti_make_new_nim(dims, datatype, 1));
  std::memcpy(n->data, values.data(), values.size() * sizeof(T));
  n->dx = n->pixdim[1] = pixdim.x;
  n->dy = n->pixdim[2] = pixdim.y;
  n->dz = n->pixdim[3] = pixdim.z;
  n->qform_code = n->sform_code = 0;
  return n;
}

// The first three rows of the sform matrix.
void set_sform(nifti_image* n, const std::array<std::array<double, 4>, 3>& rows) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) n->sto_xyz.m[r][c] = rows[r][c];
}

// Overwrites bytes of a written (uncompressed) file.
template <typename T>
void patch(const std::string& path, std::size_t offset, T value) {
  std::string bytes = read_file(path);
  std::memcpy(&bytes[offset], &value, sizeof(T));
  write_file(path, bytes);
}
constexpr std::size_t kDimOffset = 40, kDatatypeOffset = 70, kPixdimOffset = 76;

TEST(Nifti, ReadsInt16WithVoxelSizes) {
  TempDir dir;
  const std::string path = dir.file("a.nii");
  write_nifti(new_nifti(DT_INT16, pattern_values<std::int16_t>()).get(), path);
  const Volume v = clrender::read_nifti(path);
  EXPECT_EQ(v.type(), VoxelType::Int16);
  EXPECT_EQ(v.spacing(), glm::dvec3(0.5, 1.0, 2.0));
  EXPECT_EQ(v.origin(), glm::dvec3(0.0));
  expect_pattern(v);
  // Uncompressed and stored as it is: read once into page-aligned voxels.
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.bytes().data()) % 4096, 0u);
}

TEST(Nifti, ReadsGzipAndKeepsStoredTypes) {
  TempDir dir;
  const std::string u8 = dir.file("u8.nii.gz"), u16 = dir.file("u16.nii.gz"),
                    f32 = dir.file("f32.nii.gz");
  write_nifti(new_nifti(DT_UINT8, pattern_values<std::uint8_t>()).get(), u8);
  write_nifti(new_nifti(DT_UINT16, pattern_values<std::uint16_t>()).get(), u16);
  write_nifti(new_nifti(DT_FLOAT32, pattern_values<float>()).get(), f32);
  // A real gzip stream, not a plain file with a .gz name.
  EXPECT_EQ(read_file(u8).substr(0, 2), "\x1f\x8b");
  EXPECT_EQ(clrender::read_volume(u8).type(), VoxelType::UInt8);
  EXPECT_EQ(clrender::read_volume(u16).type(), VoxelType::UInt16);
  EXPECT_EQ(clrender::read_volume(f32).type(), VoxelType::Float32);
  expect_pattern(clrender::read_volume(u8));
  expect_pattern(clrender::read_volume(u16));
  expect_pattern(clrender::read_volume(f32));
}

TEST(Nifti, ConvertsOtherTypesToFloat32) {
  TempDir dir;
  const std::string d = dir.file("d.nii"), i32 = dir.file("i32.nii"), i8 = dir.file("i8.nii");
  write_nifti(new_nifti(DT_FLOAT64, pattern_values<double>()).get(), d);
  write_nifti(new_nifti(DT_INT32, pattern_values<std::int32_t>()).get(), i32);
  std::vector<std::int8_t> small(kCount);
  for (std::size_t n = 0; n < kCount; ++n) small[n] = std::int8_t(int(n) - 12);
  write_nifti(new_nifti(DT_INT8, small).get(), i8);
  for (const std::string& p : {d, i32}) {
    const Volume v = clrender::read_nifti(p);
    EXPECT_EQ(v.type(), VoxelType::Float32);
    expect_pattern(v);
  }
  const Volume v = clrender::read_nifti(i8);
  EXPECT_EQ(v.type(), VoxelType::Float32);
  EXPECT_EQ(v.voxel(0, 0, 0), -12.0);
  EXPECT_EQ(v.voxel(kNx - 1, kNy - 1, kNz - 1), 11.0);
}

TEST(Nifti, AppliesSclSlopeAndInterUnlessSlopeIsZero) {
  TempDir dir;
  const std::string scaled = dir.file("s.nii"), zero = dir.file("z.nii");
  NiftiPtr n = new_nifti(DT_INT16, pattern_values<std::int16_t>());
  n->scl_slope = 2.5f;
  n->scl_inter = -1024.0f;
  write_nifti(n.get(), scaled);
  const Volume v = clrender::read_nifti(scaled);
  EXPECT_EQ(v.type(), VoxelType::Float32);
  expect_pattern(v, 2.5, -1024.0);

  n->scl_slope = 0.0f;  // NIfTI: no scaling at all, intercept included
  n->scl_inter = 7.0f;
  write_nifti(n.get(), zero);
  const Volume z = clrender::read_nifti(zero);
  EXPECT_EQ(z.type(), VoxelType::Int16);
  expect_pattern(z);
}

TEST(Nifti, PermutesAndFlipsAnAxisAlignedSform) {
  TempDir dir;
  const std::string path = dir.file("sform.nii.gz");
  NiftiPtr n = new_nifti(DT_INT16, pattern_values<std::int16_t>(), {2.f, 1.5f, 3.f});
  n->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  set_sform(n.get(), {{{0, -1.5f, 0, 5}, {2, 0, 0, 6}, {0, 0, 3, 7}}});
  write_nifti(n.get(), path);
  testing::internal::CaptureStderr();
  const Volume v = clrender::read_nifti(path);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  expect_permuted_and_flipped(v);
}

TEST(Nifti, FollowsTheQformQuaternionWhenThereIsNoSform) {
  TempDir dir;
  const std::string path = dir.file("qform.nii");
  NiftiPtr n = new_nifti(DT_INT16, pattern_values<std::int16_t>(), {0.5f, 1.f, 2.f});
  clrender::test::set_flipping_qform(n.get());
  write_nifti(n.get(), path);
  const Volume v = clrender::read_nifti(path);
  ASSERT_EQ(v.dims(), glm::ivec3(kNx, kNy, kNz));
  EXPECT_EQ(v.spacing(), glm::dvec3(0.5, 1.0, 2.0));
  EXPECT_NEAR(v.origin().x, 10.0 - 0.5 * (kNx - 1), 1e-5);
  EXPECT_NEAR(v.origin().y, 20.0 - 1.0 * (kNy - 1), 1e-5);
  EXPECT_NEAR(v.origin().z, 30.0 - 2.0 * (kNz - 1), 1e-5);
  for (int k = 0; k < kNz; ++k)
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i)
        ASSERT_EQ(v.voxel(i, j, k), pattern(kNx - 1 - i, kNy - 1 - j, kNz - 1 - k));
}

TEST(Nifti, WarnsOnceAndKeepsVoxelSizesForARotatedSform) {
  TempDir dir;
  const std::string path = dir.file("rot.nii");
  NiftiPtr n = new_nifti(DT_UINT8, pattern_values<std::uint8_t>());
  n->sform_code = NIFTI_XFORM_ALIGNED_ANAT;
  set_sform(n.get(), {{{0.6f, -0.8f, 0, 0}, {0.8f, 0.6f, 0, 0}, {0, 0, 2, 0}}});
  write_nifti(n.get(), path);
  const auto [v, warnings] =
      read_with_log([&](clrender::Log& log) { return clrender::read_nifti(path, {&log}); });
  EXPECT_EQ(warnings, std::vector<std::string>{path + ": warning: sform: not axis-aligned; using "
                                                      "the axes' lengths as spacing"});
  EXPECT_NEAR(v.spacing().x, 1.0, 1e-6);
  EXPECT_NEAR(v.spacing().y, 1.0, 1e-6);
  EXPECT_NEAR(v.spacing().z, 2.0, 1e-6);
  expect_pattern(v);
}

TEST(Nifti, RefusesBadVoxelSizes) {
  TempDir dir;
  const std::string path = dir.file("bad.nii");
  for (float bad : {0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN()}) {
    write_nifti(new_nifti(DT_INT16, pattern_values<std::int16_t>()).get(), path);
    patch(path, kPixdimOffset + 2 * 4, bad);  // pixdim[2]
    expect_input_error([&] { clrender::read_nifti(path); }, {path, "pixdim[2] is", "> 0"});
  }
}

TEST(Nifti, RefusesTruncatedData) {
  TempDir dir;
  const std::string path = dir.file("cut.nii");
  write_nifti(new_nifti(DT_INT16, pattern_values<std::int16_t>()).get(), path);
  const std::string bytes = read_file(path);
  write_file(path, bytes.substr(0, bytes.size() - 5));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "truncated data", "the header needs 48"});
}

TEST(Nifti, RefusesTruncatedGzipData) {
  TempDir dir;
  const std::string path = dir.file("cut.nii.gz");
  std::vector<float> noise(kCount);
  for (std::size_t n = 0; n < kCount; ++n) noise[n] = std::sin(float(n) * 12.9898f) * 43758.5f;
  write_nifti(new_nifti(DT_FLOAT32, noise).get(), path);
  const std::string bytes = read_file(path);
  write_file(path, bytes.substr(0, bytes.size() - 40));
  expect_input_error([&] { clrender::read_nifti(path); }, {path, "truncated data: 66 bytes"});
}

TEST(Nifti, RefusesTruncatedHeaderAndOtherFiles) {
  TempDir dir;
  const std::string path = dir.file("short.nii");
  write_file(path, std::string(100, '\0'));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "truncated header: 100 bytes (a NIfTI-1 header has 348)"});
  write_file(path, std::string(400, 'x'));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "not a NIfTI file (sizeof_hdr is neither 348"});
  write_nifti(new_nifti(DT_INT16, pattern_values<std::int16_t>()).get(), path);
  patch(path, 344, std::uint32_t(0x12345678));  // the magic
  expect_input_error([&] { clrender::read_nifti(path); }, {path, "magic"});
}

TEST(Nifti, RefusesAbsurdSizesBeforeReadingData) {
  TempDir dir;
  const std::string path = dir.file("huge.nii");
  write_nifti(new_nifti(DT_FLOAT32, pattern_values<float>()).get(), path);
  for (int a = 1; a <= 3; ++a) patch(path, kDimOffset + 2 * a, std::int16_t(30000));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "30000x30000x30000", "exceed the 16 GiB limit"});
}

TEST(Nifti, RefusesSeriesAndUnsupportedTypes) {
  TempDir dir;
  const std::string series = dir.file("4d.nii"), rgb = dir.file("rgb.nii");
  write_nifti(new_nifti(DT_INT16, pattern_values<std::int16_t>()).get(), series);
  patch(series, kDimOffset, std::int16_t(4));
  patch(series, kDimOffset + 8, std::int16_t(2));
  expect_input_error([&] { clrender::read_nifti(series); }, {series, "dim[4] is 2"});
  write_nifti(new_nifti(DT_INT16, pattern_values<std::int16_t>()).get(), rgb);
  patch(rgb, kDatatypeOffset, std::int16_t(DT_RGB24));
  patch(rgb, kDatatypeOffset + 2, std::int16_t(24));
  expect_input_error([&] { clrender::read_nifti(rgb); }, {rgb, "datatype RGB24 is not supported"});
}

// --- NIfTI-2 (the version-2 header: 540 bytes, 64-bit sizes, doubles) ------

constexpr std::size_t kN2DimOffset = 16, kN2PixdimOffset = 104, kN2VoxOffset = 168,
                      kN2DatatypeOffset = 12;

void expect_same_volume(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.type(), b.type());
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_EQ(a.spacing(), b.spacing());
  EXPECT_EQ(a.origin(), b.origin());
  for (int k = 0; k < a.dims().z; ++k)
    for (int j = 0; j < a.dims().y; ++j)
      for (int i = 0; i < a.dims().x; ++i) ASSERT_EQ(a.voxel(i, j, k), b.voxel(i, j, k));
}

TEST(Nifti2, ReadsVoxelForVoxelAsTheSameDataInNifti1) {
  TempDir dir;
  // The sform case: axes permuted and flipped into world axes.
  NiftiPtr n = new_nifti(DT_INT16, pattern_values<std::int16_t>(), {2.f, 1.5f, 3.f});
  n->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  set_sform(n.get(), {{{0, -1.5, 0, 5}, {2, 0, 0, 6}, {0, 0, 3, 7}}});
  const std::string v1 = dir.file("sform1.nii"), v2 = dir.file("sform2.nii"),
                    v2gz = dir.file("sform2.nii.gz");
  write_nifti(n.get(), v1, 1);
  write_nifti(n.get(), v2, 2);
  write_nifti(n.get(), v2gz, 2);
  EXPECT_EQ(read_file(v2gz).substr(0, 2), "\x1f\x8b");
  const Volume a = clrender::read_volume(v1), b = clrender::read_volume(v2);
  expect_permuted_and_flipped(b);
  expect_same_volume(a, b);
  expect_same_volume(a, clrender::read_volume(v2gz));

  // The qform case (no sform), with scaling and another stored type.
  NiftiPtr q = new_nifti(DT_UINT16, pattern_values<std::uint16_t>(), {0.5f, 1.f, 2.f});
  q->qform_code = NIFTI_XFORM_SCANNER_ANAT;
  q->quatern_d = 1.0;
  q->qfac = -1.0;
  q->qoffset_x = 10.0;
  q->qoffset_y = 20.0;
  q->qoffset_z = 30.0;
  q->scl_slope = 0.5;
  q->scl_inter = 3.0;
  const std::string q1 = dir.file("q1.nii"), q2 = dir.file("q2.nii");
  write_nifti(q.get(), q1, 1);
  write_nifti(q.get(), q2, 2);
  const Volume c = clrender::read_volume(q2);
  EXPECT_EQ(c.type(), VoxelType::Float32);
  EXPECT_EQ(c.spacing(), glm::dvec3(0.5, 1.0, 2.0));
  EXPECT_NEAR(c.origin().x, 10.0 - 0.5 * (kNx - 1), 1e-9);
  EXPECT_NEAR(c.origin().z, 30.0 - 2.0 * (kNz - 1), 1e-9);
  EXPECT_EQ(c.voxel(0, 0, 0), 0.5 * pattern(kNx - 1, kNy - 1, kNz - 1) + 3.0);
  expect_same_volume(clrender::read_volume(q1), c);
}

TEST(Nifti2, RefusesBadHeaders) {
  TempDir dir;
  const std::string path = dir.file("bad2.nii");
  const auto fresh = [&] {
    write_nifti(new_nifti(DT_INT16, pattern_values<std::int16_t>()).get(), path, 2);
  };
  fresh();
  const std::string good = read_file(path);
  write_file(path, good.substr(0, 500));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "truncated header: 500 bytes (a NIfTI-2 header has 540)"});
  fresh();
  patch(path, 4, std::uint32_t(0x31312b6e));  // "n+11"
  expect_input_error(
      [&] { clrender::read_nifti(path); },
      {path, "not a NIfTI-2 file (sizeof_hdr 540, but magic is not \"n+2\" or \"ni2\")"});
  // niftilib itself writes "n+2" without the rest of the signature: read.
  fresh();
  patch(path, 8, std::uint32_t(0));
  expect_pattern(clrender::read_nifti(path));
  for (std::int64_t bad : {std::int64_t(0), std::int64_t(8), std::int64_t(-3)}) {
    fresh();
    patch(path, kN2DimOffset, bad);
    expect_input_error([&] { clrender::read_nifti(path); },
                       {path, "dim[0] is " + std::to_string(bad), "(must be 1 to 7)"});
  }
  for (std::int64_t bad : {std::int64_t(0), std::int64_t(-5), std::int64_t(1) << 40}) {
    fresh();
    patch(path, kN2DimOffset + 8 * 2, bad);
    expect_input_error([&] { clrender::read_nifti(path); },
                       {path, "dim[2] is " + std::to_string(bad), "must be 1 to 1073741824"});
  }
  fresh();
  for (int a = 1; a <= 3; ++a) patch(path, kN2DimOffset + 8 * a, std::int64_t(30000));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "30000x30000x30000", "exceed the 16 GiB limit"});
  fresh();
  patch(path, kN2VoxOffset, std::int64_t(100));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "vox_offset is 100", "at least 540"});
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    fresh();
    patch(path, kN2PixdimOffset + 2 * 8, bad);  // pixdim[2]
    expect_input_error([&] { clrender::read_nifti(path); }, {path, "pixdim[2] is", "> 0"});
  }
  fresh();
  write_file(path, good.substr(0, good.size() - 5));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "truncated data", "the header needs 48"});
  fresh();
  patch(path, kN2DimOffset, std::int64_t(4));
  patch(path, kN2DimOffset + 8 * 4, std::int64_t(2));
  expect_input_error([&] { clrender::read_nifti(path); }, {path, "dim[4] is 2"});
  fresh();
  patch(path, kN2DatatypeOffset, std::int16_t(DT_RGB24));
  patch(path, kN2DatatypeOffset + 2, std::int16_t(24));
  expect_input_error([&] { clrender::read_nifti(path); },
                     {path, "datatype RGB24 is not supported"});
}

// --- MetaImage ---------------------------------------------------------------

std::string mha_header(const std::string& type, const std::string& extra = "") {
  return "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = " + type + "\n" + extra;
}

TEST(MetaImage, ReadsBigEndianLocalDataWithSpacingAndOffset) {
  TempDir dir;
  const std::string path = dir.file("a.mha");
  write_file(path, mha_header("MET_SHORT",
                              "BinaryData = True\nBinaryDataByteOrderMSB = True\n"
                              "ElementSpacing = 0.5 1 2\nOffset = 1 -2 3\n"
                              "ElementDataFile = LOCAL\n") +
                       bytes_of(pattern_values<std::int16_t>(), /*big_endian=*/true));
  const Volume v = clrender::read_volume(path);
  EXPECT_EQ(v.type(), VoxelType::Int16);
  EXPECT_EQ(v.spacing(), glm::dvec3(0.5, 1.0, 2.0));
  EXPECT_EQ(v.origin(), glm::dvec3(1.0, -2.0, 3.0));
  expect_pattern(v);
}

TEST(MetaImage, ReadsDetachedRawData) {
  TempDir dir;
  const std::string path = dir.file("a.MHD");
  write_file(dir.file("a.raw"), bytes_of(pattern_values<std::uint16_t>(), false));
  write_file(path, mha_header("MET_USHORT", "ElementDataFile = a.raw\n"));
  const Volume v = clrender::read_volume(path);
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  expect_pattern(v);
}

// One file per z slice, named by a pattern; then the patterns MetaIO would
// divide by zero on or misuse as a format.
TEST(MetaImage, ReadsSlicePatternsAndRefusesAMissingOrZeroStep) {
  TempDir dir;
  const std::string all = bytes_of(pattern_values<std::uint16_t>(), false);
  const std::size_t slice = all.size() / 2;  // DimSize 4 3 2
  write_file(dir.file("s1.raw"), all.substr(0, slice));
  write_file(dir.file("s2.raw"), all.substr(slice));
  const std::string path = dir.file("p.mhd");
  write_file(path, mha_header("MET_USHORT", "ElementDataFile = s%d.raw 1 2 1\n"));
  expect_pattern(clrender::read_volume(path));
  // MetaIO takes STEP from the last word, and passes the pattern to sprintf.
  for (const char* bad : {"s%d.raw 1 2", "s%d.raw 1 2 0", "s%d.raw 1 2 x", "s%d.raw 1 2 1 0",
                          "%LOCAL cing = 1 1 t2Ty", "%sLOALC", "s%d_%d.raw", "s%x.raw", "s.raw%"}) {
    write_file(path, mha_header("MET_USHORT", std::string("ElementDataFile = ") + bad + "\n"));
    expect_input_error(
        [&] { clrender::read_metaimage(path); },
        {path, std::string("ElementDataFile '") + bad + "'", "PATTERN [MIN MAX STEP]"});
  }
}

TEST(MetaImage, RefusesSliceLists) {
  TempDir dir;
  const std::string path = dir.file("l.mhd");
  write_file(dir.file("a.raw"), std::string(12, 'a'));
  write_file(dir.file("b.raw"), std::string(12, 'b'));
  write_file(path, mha_header("MET_UCHAR", "ElementDataFile = LIST\na.raw\nb.raw\n"));
  expect_input_error([&] { clrender::read_metaimage(path); },
                     {path, "ElementDataFile LIST", "not supported"});
}

// zlib's deflate with the zlib header (what MetaIO writes) or the gzip one
// (window bits 15 + 16), which MetaIO also read.
std::string deflated(const std::string& bytes, bool gzip) {
  z_stream z{};
  EXPECT_EQ(
      deflateInit2(&z, Z_BEST_COMPRESSION, Z_DEFLATED, gzip ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY),
      Z_OK);
  std::string out(deflateBound(&z, uLong(bytes.size())) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = uInt(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(&out[0]);
  z.avail_out = uInt(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

TEST(MetaImage, ReadsZlibAndGzipCompressedDataWithAndWithoutItsSize) {
  TempDir dir;
  const std::string data = bytes_of(pattern_values<double>(), false);
  for (const bool gzip : {false, true}) {
    const std::string z = deflated(data, gzip);
    const std::string sized =
        "CompressedData = True\nCompressedDataSize = " + std::to_string(z.size()) +
        "\nElementSpacing = 0.25 0.5 4\n";
    // LOCAL, with the size (as MetaIO writes it) and without (to the end).
    for (const std::string& extra : {sized, std::string("CompressedData = True\n")}) {
      const std::string path = dir.file("c.mha");
      write_file(path, mha_header("MET_DOUBLE", extra + "ElementDataFile = LOCAL\n") + z);
      const Volume v = clrender::read_volume(path);
      EXPECT_EQ(v.type(), VoxelType::Float32);
      expect_pattern(v);
    }
    // The stream must end, its checksum right, exactly where DimSize does.
    const std::string path = dir.file("bad.mha");
    const std::string header =
        mha_header("MET_DOUBLE", "CompressedData = True\nElementDataFile = LOCAL\n");
    write_file(path, header + deflated(data + "x", gzip));
    expect_input_error([&] { clrender::read_volume(path); },
                       {path, "it holds more than the 192 bytes the header needs"});
    write_file(path, header + z.substr(0, z.size() - 3));
    expect_input_error([&] { clrender::read_volume(path); },
                       {path, "cannot read compressed data: the stream ends early"});
    std::string corrupt = z;
    corrupt[corrupt.size() - 2] = char(corrupt[corrupt.size() - 2] ^ 0x55);  // the checksum
    write_file(path, header + corrupt);
    expect_input_error([&] { clrender::read_volume(path); },
                       {path, "cannot read compressed data: incorrect"});
    // Detached (.zraw, as MetaIO names it), without the size.
    write_file(dir.file("c.zraw"), z);
    const std::string mhd = dir.file("c.mhd");
    write_file(mhd, mha_header("MET_DOUBLE", "CompressedData = True\nElementDataFile = c.zraw\n"));
    expect_pattern(clrender::read_volume(mhd));
  }
}

// What MetaImage headers say besides the common keys, as MetaIO read them:
// ASCII data, HeaderSize (bytes to skip, or -1: the data ends the file),
// ElementSize standing in for a missing ElementSpacing, Origin and Position
// for Offset, ElementByteOrderMSB for BinaryDataByteOrderMSB.
TEST(MetaImage, ReadsAsciiDataHeaderSizeAndTheOtherSpellings) {
  TempDir dir;
  const std::string path = dir.file("a.mha");
  std::string ascii;
  for (int v : pattern_values<int>()) ascii += std::to_string(v) + (v % 3 ? " " : "\n");
  write_file(path,
             mha_header("MET_SHORT", "BinaryData = False\nElementDataFile = LOCAL\n") + ascii);
  expect_pattern(clrender::read_volume(path));
  write_file(path, mha_header("MET_SHORT", "BinaryData = False\nElementDataFile = LOCAL\n") +
                       ascii.substr(0, ascii.size() / 2));
  expect_input_error([&] { clrender::read_volume(path); }, {path, "cannot read ASCII data: value"});
  write_file(path, mha_header("MET_UCHAR", "BinaryData = False\nElementDataFile = LOCAL\n") +
                       "1 2 300" + std::string(21 * 2, ' ') + ascii);
  expect_input_error([&] { clrender::read_volume(path); },
                     {path, "value 2 is 300, outside the element type's range"});

  const std::string raw = bytes_of(pattern_values<std::uint16_t>(), true);
  write_file(dir.file("h.raw"), std::string(100, 'h') + raw);
  const std::string mhd = dir.file("h.mhd");
  write_file(mhd, mha_header("MET_USHORT",
                             "HeaderSize = 100\nElementByteOrderMSB = True\n"
                             "ElementSize = 2 3 4\nOrigin = 1 2 3\nElementDataFile = h.raw\n"));
  Volume v = clrender::read_volume(mhd);
  expect_pattern(v);
  EXPECT_EQ(v.spacing(), glm::dvec3(2.0, 3.0, 4.0));
  EXPECT_EQ(v.origin(), glm::dvec3(1.0, 2.0, 3.0));
  write_file(mhd,
             mha_header("MET_USHORT",
                        "HeaderSize = -1\nBinaryDataByteOrderMSB = True\nElementSize = 2 3 4\n"
                        "ElementSpacing = 1 1 1\nPosition = 1 2 3\nElementDataFile = h.raw\n"));
  v = clrender::read_volume(mhd);
  expect_pattern(v);
  EXPECT_EQ(v.spacing(), glm::dvec3(1.0, 1.0, 1.0));
  write_file(mhd, mha_header("MET_USHORT",
                             "ElementByteOrderMSB = True\nBinaryDataByteOrderMSB = False\n"
                             "ElementDataFile = h.raw\n"));
  expect_input_error([&] { clrender::read_volume(mhd); },
                     {mhd, "BinaryDataByteOrderMSB contradicts ElementByteOrderMSB"});
  // An unknown key, however long, is skipped; an odd AnatomicalOrientation
  // is a warning (the TransformMatrix places the grid).
  write_file(path,
             mha_header("MET_USHORT", std::string(300, 'K') + " = 1\nAnatomicalOrientation = XYZ\n"
                                                              "ElementDataFile = LOCAL\n") +
                 bytes_of(pattern_values<std::uint16_t>(), false));
  const auto [w, warnings] = read_with_log([&](clrender::Log& log) {
    return clrender::read_metaimage(path, clrender::ReadOptions{&log});
  });
  expect_pattern(w);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("AnatomicalOrientation 'XYZ'"), std::string::npos) << warnings[0];
}

TEST(MetaImage, PermutesAndFlipsAnAxisAlignedTransformMatrix) {
  TempDir dir;
  const std::string path = dir.file("t.mha");
  // Row a of TransformMatrix is axis a's direction.
  write_file(path, mha_header("MET_SHORT",
                              "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 5 6 7\n"
                              "ElementSpacing = 2 1.5 3\nBinaryDataByteOrderMSB = False\n"
                              "ElementDataFile = LOCAL\n") +
                       bytes_of(pattern_values<std::int16_t>(), false));
  expect_permuted_and_flipped(clrender::read_metaimage(path));
}

TEST(MetaImage, RefusesTruncatedAndCorruptData) {
  TempDir dir;
  const std::string path = dir.file("cut.mha");
  write_file(path, mha_header("MET_USHORT", "ElementDataFile = LOCAL\n") +
                       bytes_of(pattern_values<std::uint16_t>(), false).substr(0, 30));
  expect_input_error([&] { clrender::read_metaimage(path); },
                     {path, "cannot read data: truncated, 30 bytes where the header needs 48"});

  const std::string z = dir.file("z.mha");
  write_file(z, mha_header("MET_USHORT",
                           "CompressedData = True\nCompressedDataSize = 20\n"
                           "ElementDataFile = LOCAL\n") +
                    std::string(20, 'q'));
  expect_input_error([&] { clrender::read_metaimage(z); }, {z, "cannot read compressed data"});
  // MetaIO allocates CompressedDataSize bytes before reading them.
  write_file(z, mha_header("MET_USHORT",
                           "CompressedData = True\nCompressedDataSize = 99999999999999\n"
                           "ElementDataFile = LOCAL\n") +
                    std::string(20, 'q'));
  expect_input_error([&] { clrender::read_metaimage(z); },
                     {z, "truncated, 20 bytes where CompressedDataSize is 99999999999999"});
  write_file(z, mha_header("MET_USHORT",
                           "CompressedData = True\nCompressedDataSize = -5\n"
                           "ElementDataFile = LOCAL\n") +
                    std::string(20, 'q'));
  expect_input_error([&] { clrender::read_metaimage(z); }, {z, "CompressedDataSize is -5"});
  // An ElementDataFile key naming nothing: MetaIO would size the data from
  // a failed stream.
  write_file(z, mha_header("MET_USHORT", "CompressedData = True\nElementDataFile =\n"));
  expect_input_error([&] { clrender::read_metaimage(z); }, {z, "ElementDataFile is missing"});

  const std::string missing = dir.file("m.mhd");
  write_file(missing, mha_header("MET_USHORT", "ElementDataFile = nowhere.raw\n"));
  expect_input_error([&] { clrender::read_metaimage(missing); },
                     {missing, "ElementDataFile 'nowhere.raw' is not a readable file"});
  // A detached file one byte short.
  const std::string shortish = dir.file("s.mhd");
  write_file(dir.file("s.raw"), bytes_of(pattern_values<std::uint16_t>(), false).substr(1));
  write_file(shortish, mha_header("MET_USHORT", "ElementDataFile = s.raw\n"));
  expect_input_error([&] { clrender::read_metaimage(shortish); },
                     {shortish, "truncated, 47 bytes where the header needs 48"});
}

TEST(MetaImage, RefusesBadHeaders) {
  TempDir dir;
  const std::string path = dir.file("bad.mha");
  const std::string data = bytes_of(pattern_values<std::uint16_t>(), false);
  auto expect = [&](const std::string& header, std::initializer_list<std::string> parts) {
    write_file(path, header + data);
    expect_input_error([&] { clrender::read_metaimage(path); }, parts);
  };
  expect(
      "ObjectType = Image\nNDims = 2\nDimSize = 4 6\nElementType = MET_USHORT\n"
      "ElementDataFile = LOCAL\n",
      {path, "NDims is 2"});
  // MetaIO would read this many DimSize values (minutes); refused first.
  for (const char* n : {"2147483647", "-5", "1e9", "666666666666666666666666666666666663"}) {
    expect(std::string("ObjectType = Image\nNDims = ") + n +
               "\nDimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n",
           {path, std::string("NDims is ") + std::string(n).substr(0, 40), "need a 3-D volume"});
  }
  // Each line is KEY = VALUE with a name for a key; MetaIO also split at ':'
  // and read numbers past line ends ("NDims:= 6666...", a fuzzer timeout
  // when MetaIO read the header).
  for (const char* line : {"NDims:= 666666666666666666666666666666666663\n", "NDims : 2147483647\n",
                           "NDims =\n 2147483647\n", "NDims=:=-5\n", "N Dims = 3\n"}) {
    expect(std::string("ObjectType = Image\n") + line +
               "DimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n",
           {path, "not a readable MetaImage header: line 2"});
  }
  expect(mha_header("MET_USHORT", "NDims = 3\nElementDataFile = LOCAL\n"),
         {path, "line 5: NDims appears twice (also line 2)"});
  expect(
      "ObjectType = Image\nDimSize = 4 3 2\nNDims = 3\nElementType = MET_USHORT\n"
      "ElementDataFile = LOCAL\n",
      {path, "line 2: DimSize before NDims"});
  expect(
      "ObjectType = Image\nNDims = 3\nDimSize = 4 3\nElementType = MET_USHORT\n"
      "ElementDataFile = LOCAL\n",
      {path, "line 3: DimSize has 2 values (need 3)"});
  expect(mha_header("MET_USHORT", "TransformMatrix = 1 0 0 0 1 0 0 0\nElementDataFile = LOCAL\n"),
         {path, "TransformMatrix has 8 values (need 9)"});
  expect(mha_header("MET_USHORT", "Offset = 1 2 3\nOrigin = 1 2 3\nElementDataFile = LOCAL\n"),
         {path, "Origin and Offset both give the origin"});
  expect(mha_header("MET_USHORT", "BinaryDataByteOrderMSB = maybe\nElementDataFile = LOCAL\n"),
         {path, "BinaryDataByteOrderMSB is 'maybe' (True or False)"});
  expect(mha_header("MET_USHORT", "ObjectType = Tube\nElementDataFile = LOCAL\n"),
         {path, "line 5: ObjectType appears twice"});
  expect(
      "ObjectType = Tube\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_USHORT\n"
      "ElementDataFile = LOCAL\n",
      {path, "ObjectType is 'Tube' (need Image)"});
  expect(mha_header("MET_USHORT", "HeaderSize = -2\nElementDataFile = LOCAL\n"),
         {path, "HeaderSize is -2"});
  // Binary bytes before any ElementDataFile line; a header that just ends.
  expect(mha_header("MET_USHORT"), {path, "line 5: holds a control character"});
  write_file(path, mha_header("MET_USHORT"));
  expect_input_error([&] { clrender::read_metaimage(path); },
                     {path, "no ElementDataFile line (it ends the header)"});
  expect("ObjectType = Image\nNDims = 3\nElementType = MET_USHORT\nElementDataFile = LOCAL\n",
         {path, "no DimSize"});
  expect(mha_header("MET_USHORT", "ElementNumberOfChannels = 3\nElementDataFile = LOCAL\n"),
         {path, "ElementNumberOfChannels is 3"});
  for (const char* s : {"0", "-1"}) {
    expect(mha_header("MET_USHORT",
                      std::string("ElementSpacing = 1 ") + s + " 1\nElementDataFile = LOCAL\n"),
           {path, "ElementSpacing 1 is", "> 0"});
  }
  expect(mha_header("MET_USHORT", "ElementSpacing = 1 nan 1\nElementDataFile = LOCAL\n"),
         {path,
          "not a readable MetaImage header: line 5: ElementSpacing: 'nan' is not a finite number"});
  expect(mha_header("MET_USHORT", "ElementType = MET_FLOAT\nElementDataFile = LOCAL\n"),
         {path, "ElementType appears twice"});
  expect(mha_header("MET_UCHAR_ARRAY", "ElementDataFile = LOCAL\n"),
         {path, "ElementType MET_UCHAR_ARRAY is not supported"});
  expect(
      "ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\nElementType = "
      "MET_FLOAT\nElementDataFile = LOCAL\n",
      {path, "100000x100000x100000", "exceed the 16 GiB limit"});
  write_file(path, "this is not a header\n");
  expect_input_error([&] { clrender::read_metaimage(path); }, {path, "not a readable MetaImage"});
}

// --- Raw ---------------------------------------------------------------------

RawLayout raw_layout(SampleType type, ByteOrder order) {
  RawLayout l;
  l.dims = {kNx, kNy, kNz};
  l.type = type;
  l.byte_order = order;
  l.spacing = {0.5, 1.0, 2.0};
  l.origin = {1.0, 2.0, 3.0};
  return l;
}

TEST(Raw, ReadsEitherByteOrderAndConverts) {
  TempDir dir;
  const std::string path = dir.file("a.raw");
  write_file(path, bytes_of(pattern_values<std::uint16_t>(), true));
  Volume v = clrender::read_raw(path, raw_layout(SampleType::UInt16, ByteOrder::Big));
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  EXPECT_EQ(v.spacing(), glm::dvec3(0.5, 1.0, 2.0));
  EXPECT_EQ(v.origin(), glm::dvec3(1.0, 2.0, 3.0));
  expect_pattern(v);
  // Read once into page-aligned voxels, used in place by CPU devices.
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.bytes().data()) % 4096, 0u);
  write_file(path, bytes_of(pattern_values<float>(), false));
  expect_pattern(clrender::read_raw(path, raw_layout(SampleType::Float32, ByteOrder::Little)));
  write_file(path, bytes_of(pattern_values<std::int32_t>(), true));
  v = clrender::read_raw(path, raw_layout(SampleType::Int32, ByteOrder::Big));
  EXPECT_EQ(v.type(), VoxelType::Float32);
  expect_pattern(v);
}

TEST(Raw, RefusesAFileWhoseSizeIsNotExactlyTheLayouts) {
  TempDir dir;
  const std::string path = dir.file("a.raw");
  const std::string bytes = bytes_of(pattern_values<std::uint16_t>(), false);
  for (const std::string& b : {bytes.substr(0, 47), bytes + "x"}) {
    write_file(path, b);
    expect_input_error(
        [&] { clrender::read_raw(path, raw_layout(SampleType::UInt16, ByteOrder::Little)); },
        {path,
         "file has " + std::to_string(b.size()) + " bytes but 4x3x2 uint16 needs exactly 48"});
  }
}

TEST(Raw, RefusesAbsurdDimsAndBadSpacing) {
  TempDir dir;
  const std::string path = dir.file("a.raw");
  write_file(path, bytes_of(pattern_values<std::uint16_t>(), false));
  RawLayout l = raw_layout(SampleType::UInt16, ByteOrder::Little);
  l.dims = {100000, 100000, 100000};
  expect_input_error([&] { clrender::read_raw(path, l); },
                     {path, "100000x100000x100000 uint16", "exceed the 16 GiB limit"});
  l.dims = {0, 3, 2};
  expect_input_error([&] { clrender::read_raw(path, l); }, {path, "at least 1"});
  for (double s : {0.0, -1.0, std::nan("")}) {
    l = raw_layout(SampleType::UInt16, ByteOrder::Little);
    l.spacing.y = s;
    expect_input_error([&] { clrender::read_raw(path, l); }, {path, "raw spacing 1 is", "> 0"});
  }
}

TEST(Raw, ParsesSampleTypeNames) {
  EXPECT_EQ(clrender::parse_sample_type("uint16", "--raw-type"), SampleType::UInt16);
  EXPECT_EQ(clrender::parse_sample_type("double", "--raw-type"), SampleType::Float64);
  expect_input_error([] { clrender::parse_sample_type("short", "--raw-type"); },
                     {"--raw-type: 'short' is not a sample type"});
}

TEST(ReadVolume, NamesEverySupportedFormatForUnknownExtensions) {
  TempDir dir;
  const std::string path = dir.file("a.raw");
  write_file(path, "x");
  expect_input_error([&] { clrender::read_volume(path); },
                     {path, "unsupported volume format '.raw'", ".nii.gz", ".mha", "--raw-dims"});
}

}  // namespace
