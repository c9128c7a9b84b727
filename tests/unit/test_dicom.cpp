// The DICOM reader (host/io/dicom_reader.cpp) on series the tests write
// with GDCM (tests/support/dicom_writer): known stored values, file names
// that are not in position order, orientations, rescale, sign, multi-frame,
// compressed transfer syntaxes; then every refusal. Last, real files from
// Debian's python3-pydicom, when it is installed.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "dicom_writer.hpp"
#include "volume_test_util.hpp"

using clrender::ReadOptions;
using clrender::Volume;
using clrender::VoxelType;
using clrender::test::DicomSeries;
using clrender::test::expect_input_error;
using clrender::test::read_with_log;
using clrender::test::TempDir;
using clrender::test::write_dicom_multiframe;
using clrender::test::write_dicom_report;
using clrender::test::write_dicom_series;
using clrender::test::write_file;
namespace fs = std::filesystem;

namespace {

// Voxel for voxel, with the grid.
void expect_same_volume(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_EQ(a.type(), b.type());
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(a.spacing()[c], b.spacing()[c], 1e-9) << c;
    EXPECT_NEAR(a.origin()[c], b.origin()[c], 1e-9) << c;
  }
  const glm::ivec3 d = a.dims();
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j)
      for (int i = 0; i < d.x; ++i) ASSERT_EQ(a.voxel(i, j, k), b.voxel(i, j, k)) << i << j << k;
}

// The series' stored values, mapped through slope and intercept, in file
// axes (identity orientation).
void expect_values(const Volume& v, const DicomSeries& s) {
  ASSERT_EQ(v.dims(), s.dims);
  for (int k = 0; k < s.dims.z; ++k)
    for (int j = 0; j < s.dims.y; ++j)
      for (int i = 0; i < s.dims.x; ++i)
        ASSERT_EQ(v.voxel(i, j, k), float(s.slope * s.value(i, j, k) + s.intercept))
            << i << "," << j << "," << k;
}

TEST(Dicom, ReadsASeriesInPositionOrderNotNameOrder) {
  TempDir dir;
  DicomSeries s;
  const std::vector<std::string> names = write_dicom_series(dir.path().string(), s);
  std::vector<std::string> sorted = names;
  std::sort(sorted.begin(), sorted.end());
  ASSERT_NE(sorted, names) << "the names must not be in position order";
  const Volume v = clrender::read_volume(dir.path().string());
  EXPECT_EQ(v.type(), VoxelType::UInt16);
  EXPECT_EQ(v.spacing(), glm::dvec3(0.75, 0.5, 2.0));
  EXPECT_EQ(v.origin(), glm::dvec3(-10.0, 20.0, 30.0));
  expect_values(v, s);
  // One file of the series reads the whole series from its folder.
  expect_same_volume(clrender::read_volume(dir.file(names[3])), v);
  // A .dcm name goes to the same reader.
  fs::rename(dir.file(names[0]), dir.file(names[0] + ".dcm"));
  expect_same_volume(clrender::read_volume(dir.file(names[0] + ".dcm")), v);
}

TEST(Dicom, AppliesTheRescaleSoCtComesOutInHounsfieldUnits) {
  TempDir dir;
  DicomSeries s;
  s.bits = 16;
  s.value = [](int i, int j, int k) { return 1000.0 * k + 10 * j + i; };  // 0..5035
  s.intercept = -1024.0;
  write_dicom_series(dir.path().string(), s);
  // Integer HU that fit int16: int16.
  Volume v = clrender::read_volume(dir.path().string());
  EXPECT_EQ(v.type(), VoxelType::Int16);
  expect_values(v, s);
  EXPECT_EQ(v.value_min(), -1024.0);
  // Signed stored values, and an intercept that takes some below -32768:
  // float32.
  TempDir low_dir;
  s.is_signed = true;
  s.value = [](int i, int j, int k) { return -32000.0 + 10 * j + i + 1000 * k; };
  write_dicom_series(low_dir.path().string(), s);
  v = clrender::read_volume(low_dir.path().string());
  EXPECT_EQ(v.type(), VoxelType::Float32);
  expect_values(v, s);
  EXPECT_EQ(v.value_min(), -33024.0);
  TempDir signed_dir;
  s.is_signed = true;
  s.value = [](int i, int j, int k) { return 800.0 * k - 2000 + 10 * j + i; };
  write_dicom_series(signed_dir.path().string(), s);
  v = clrender::read_volume(signed_dir.path().string());
  EXPECT_EQ(v.type(), VoxelType::Int16);
  expect_values(v, s);
  EXPECT_EQ(v.value_min(), -3024.0);
  // A fractional slope: float32.
  TempDir scaled_dir;
  s.slope = 0.25;
  s.intercept = 3.5;
  write_dicom_series(scaled_dir.path().string(), s);
  v = clrender::read_volume(scaled_dir.path().string());
  EXPECT_EQ(v.type(), VoxelType::Float32);
  expect_values(v, s);
}

TEST(Dicom, ReadsSignedAndEightBitPixels) {
  TempDir dir, dir8;
  DicomSeries s;
  s.is_signed = true;
  s.value = [](int i, int j, int k) { return -100.0 * k + 7 * j - i; };
  write_dicom_series(dir.path().string(), s);
  Volume v = clrender::read_volume(dir.path().string());
  EXPECT_EQ(v.type(), VoxelType::Int16);
  expect_values(v, s);
  DicomSeries b;
  b.bits = 8;
  b.value = [](int i, int j, int k) { return 40.0 * k + 9 * j + i; };
  write_dicom_series(dir8.path().string(), b);
  v = clrender::read_volume(dir8.path().string());
  EXPECT_EQ(v.type(), VoxelType::UInt8);
  expect_values(v, b);
}

// A sagittal series (rows along -y, columns along -z, slices along +x in
// LPS) against the same samples as NRRD with the same world vectors: the
// reader puts both into world axes the same way, so the volumes (and any
// image of them) are equal.
TEST(Dicom, OrientationIntoWorldAxesEqualsNrrdOfTheSameData) {
  TempDir dir;
  DicomSeries s;
  s.row = {0, -1, 0};
  s.column = {0, 0, -1};
  write_dicom_series(dir.path().string(), s);
  const Volume v = clrender::read_volume(dir.path().string());
  // World x (the normal) has the slices, y the columns, z the rows.
  EXPECT_EQ(v.dims(), glm::ivec3(s.dims.z, s.dims.x, s.dims.y));
  EXPECT_EQ(v.spacing(), glm::dvec3(2.0, 0.75, 0.5));

  std::string nrrd =
      "NRRD0004\ntype: uint16\ndimension: 3\nspace: left-posterior-superior\nsizes: 5 4 6\n"
      "space directions: (0,-0.75,0) (0,0,-0.5) (2,0,0)\nspace origin: (-10,20,30)\n"
      "endian: little\nencoding: raw\n\n";
  for (int k = 0; k < s.dims.z; ++k)
    for (int j = 0; j < s.dims.y; ++j)
      for (int i = 0; i < s.dims.x; ++i) {
        const std::uint16_t x = std::uint16_t(s.value(i, j, k));
        nrrd += char(x & 0xff);
        nrrd += char(x >> 8);
      }
  const std::string path = dir.file("same.nrrd");
  write_file(path, nrrd);
  expect_same_volume(v, clrender::read_volume(path));
  // The origin is the corner with the smallest world coordinates.
  EXPECT_EQ(v.origin(), glm::dvec3(-10.0, 20.0 - 0.75 * 4, 30.0 - 0.5 * 3));
}

TEST(Dicom, ReadsAnEnhancedMultiFrameFileWithFramesOutOfOrder) {
  TempDir dir, series_dir;
  DicomSeries s;
  s.intercept = -1024.0;
  s.value = [](int i, int j, int k) { return 200.0 * k + 10 * j + i; };
  const std::string path = dir.file("enhanced.dcm");
  write_dicom_multiframe(path, s);
  write_dicom_series(series_dir.path().string(), s);
  const Volume v = clrender::read_volume(path);
  expect_values(v, s);
  expect_same_volume(v, clrender::read_volume(series_dir.path().string()));
  // The same file found in a folder.
  expect_same_volume(clrender::read_volume(dir.path().string()), v);
}

TEST(Dicom, DecodesCompressedAndOtherTransferSyntaxes) {
  DicomSeries s;
  s.dims = {64, 48, 3};  // OpenJPEG's encoder fails on tiny images
  s.is_signed = true;
  s.value = [](int i, int j, int k) { return 300.0 * k - 700 + 31 * j + 7 * i; };
  TempDir plain;
  write_dicom_series(plain.path().string(), s);
  const Volume expected = clrender::read_volume(plain.path().string());
  for (const char* ts : {"implicit", "big-endian", "rle", "jpeg-lossless", "jpeg-ls", "jpeg2000"}) {
    SCOPED_TRACE(ts);
    TempDir dir;
    s.transfer_syntax = ts;
    write_dicom_series(dir.path().string(), s);
    expect_same_volume(clrender::read_volume(dir.path().string()), expected);
  }
}

TEST(Dicom, RefusesSeveralSeriesListingThemAndReadsTheOneAsked) {
  TempDir dir;
  DicomSeries a, b;
  a.series_uid = "1.2.3.4.1";
  a.description = "head";
  b.series_uid = "1.2.3.4.2";
  b.modality = "MR";
  b.description = "t1";
  b.dims = {5, 4, 3};
  b.origin = {0, 0, 0};
  b.name_prefix = "MR";
  write_dicom_series(dir.path().string(), a);
  write_dicom_series(dir.path().string(), b);
  expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                     {dir.path().string(), "2 series; pick one (--series UID)",
                      "1.2.3.4.1 (CT, 'head', 6 slices)", "1.2.3.4.2 (MR, 't1', 3 slices)"});
  ReadOptions pick;
  pick.series = "1.2.3.4.2";
  EXPECT_EQ(clrender::read_volume(dir.path().string(), pick).dims(), glm::ivec3(5, 4, 3));
  pick.series = "1.2.3.4.1";
  expect_values(clrender::read_volume(dir.path().string(), pick), a);
  pick.series = "9.9";
  expect_input_error([&] { clrender::read_volume(dir.path().string(), pick); },
                     {dir.path().string(), "no series 9.9 (there are 1.2.3.4.1 (CT"});
}

TEST(Dicom, RefusesAMissingSliceUnevenSpacingAndTwoSlicesInOnePlace) {
  DicomSeries s;
  {
    TempDir dir;
    const std::vector<std::string> names = write_dicom_series(dir.path().string(), s, {2});
    expect_input_error(
        [&] { clrender::read_volume(dir.path().string()); },
        {dir.path().string(), "a slice is missing between " + names[1] + " and " + names[3],
         "4 apart where the spacing is 2"});
  }
  {
    TempDir dir;
    DicomSeries u = s;
    u.offsets = {0, 2, 4, 6.5, 8.5, 10.5};
    const std::vector<std::string> names = write_dicom_series(dir.path().string(), u);
    expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                       {dir.path().string(), "slice spacing is not uniform: " + names[2] + " and " +
                                                 names[3] + " are 2.5 apart"});
  }
  {
    TempDir dir;
    DicomSeries d = s;
    d.offsets = {0, 2, 4, 4, 6, 8};
    write_dicom_series(dir.path().string(), d);
    expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                       {dir.path().string(), "two slices at the same position"});
  }
}

TEST(Dicom, RefusesMixedSizesMixedOrientationsAndAGantryTilt) {
  DicomSeries s;
  {
    TempDir dir, other;
    const std::vector<std::string> names = write_dicom_series(dir.path().string(), s);
    DicomSeries big = s;
    big.dims = {6, 4, 6};
    const std::vector<std::string> big_names = write_dicom_series(other.path().string(), big);
    fs::copy_file(other.file(big_names[4]), dir.file(names[4]),
                  fs::copy_options::overwrite_existing);
    expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                       {dir.file(names[4]), "6x4 pixels where", "5x4", "mixed sizes"});
  }
  {
    TempDir dir, other;
    const std::vector<std::string> names = write_dicom_series(dir.path().string(), s);
    DicomSeries turned = s;
    turned.row = {0.6, 0.8, 0};
    turned.column = {-0.8, 0.6, 0};
    const std::vector<std::string> turned_names = write_dicom_series(other.path().string(), turned);
    fs::copy_file(other.file(turned_names[1]), dir.file(names[1]),
                  fs::copy_options::overwrite_existing);
    expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                       {names[1], "ImageOrientationPatient differs", "mixed orientations"});
  }
  {
    TempDir dir;
    DicomSeries tilted = s;
    tilted.shear = {0, 0.3, 0};
    write_dicom_series(dir.path().string(), tilted);
    expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                       {dir.path().string(), "gantry tilt of 8.53 degrees", "not supported"});
  }
}

TEST(Dicom, SkipsOtherFilesAndObjectsWithoutImagesWithAWarning) {
  TempDir dir;
  DicomSeries s;
  write_dicom_series(dir.path().string(), s);
  write_file(dir.file("notes.txt"), "not a DICOM file\n");
  write_dicom_report(dir.file("report"), s.series_uid);
  const auto [v, warnings] = read_with_log([&](clrender::Log& log) {
    return clrender::read_volume(dir.path().string(), ReadOptions{&log});
  });
  expect_values(v, s);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("1 file skipped, not DICOM: notes.txt"), std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[1].find("1 DICOM object without an image skipped: report"), std::string::npos)
      << warnings[1];
  // Given alone, the report is refused.
  expect_input_error([&] { clrender::read_dicom(dir.file("report")); },
                     {dir.file("report"), "DICOM object with no image"});
}

TEST(Dicom, RefusesOneSliceAnEmptyFolderAndNonDicom) {
  TempDir dir, empty;
  DicomSeries s;
  s.dims.z = 1;
  write_dicom_series(dir.path().string(), s);
  expect_input_error(
      [&] { clrender::read_volume(dir.path().string()); },
      {dir.path().string(), "has one slice (a 2-D image; a volume needs two or more)"});
  expect_input_error([&] { clrender::read_volume(empty.path().string()); },
                     {empty.path().string(), "no DICOM files in the folder"});
  write_file(empty.file("x.dcm"), std::string(300, 'x'));
  expect_input_error([&] { clrender::read_volume(empty.file("x.dcm")); },
                     {empty.file("x.dcm"), "not a DICOM file (no \"DICM\""});
}

// Debian's GDCM aborts the process on malformed files (its assertions are
// compiled in), so the reader walks each file's structure first.
TEST(Dicom, RefusesMalformedFilesBeforeGdcmSeesThem) {
  TempDir dir;
  DicomSeries s;
  const std::vector<std::string> names = write_dicom_series(dir.path().string(), s);
  const std::string victim = dir.file(names[2]);
  const std::string good = clrender::test::read_file(victim);
  const auto expect_malformed = [&](const std::string& bytes, const std::string& why) {
    write_file(victim, bytes);
    expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                       {victim, "malformed DICOM at byte", why});
  };
  expect_malformed(good.substr(0, good.size() - 7), "runs past");
  std::string longer = good;
  const std::size_t pixel = longer.rfind(std::string("\xe0\x7f\x10\x00", 4));
  ASSERT_NE(pixel, std::string::npos);
  longer[pixel + 8] = char(longer[pixel + 8] + 2);  // the pixel data's length (OW: after 4 bytes)
  expect_malformed(longer, "runs past");
  std::string meta = good;
  meta[132 + 8] = char(meta[132 + 8] + 1);  // the meta group's length
  expect_malformed(meta, "(0002,0000) does not match");
  // An attribute read as a typed value, with another VR: GDCM asserts.
  std::string high_bit = good;
  const std::size_t hb =
      high_bit.find(std::string("\x28\x00\x02\x01"
                                "US",
                                6));
  ASSERT_NE(hb, std::string::npos);
  high_bit[hb + 4] = 'S';
  high_bit[hb + 5] = 'S';
  expect_malformed(high_bit, "(0028,0102) HighBit with VR SS (must be US)");
  std::string slope = good;
  const std::size_t rs =
      slope.find(std::string("\x28\x00\x53\x10"
                             "DS",
                             6));
  ASSERT_NE(rs, std::string::npos);
  slope[rs + 4] = 'L';
  slope[rs + 5] = 'O';
  expect_malformed(slope, "(0028,1053) RescaleSlope with VR LO (must be DS)");
  // Every file of the series is greyscale, as the first one is (GDCM's
  // image reader asserted on a palette image without its tables).
  const auto with_photometric = [&](const std::string& pi) {
    std::string bytes = good;
    const std::size_t at = bytes.find("MONOCHROME2");
    EXPECT_NE(at, std::string::npos);
    bytes.replace(at, pi.size(), pi);
    return bytes;
  };
  write_file(victim, with_photometric("PALETTE COL"));
  expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                     {victim, "PhotometricInterpretation PALETTE COL (only greyscale"});
  write_file(victim, with_photometric("MONOCHROME1"));
  expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                     {victim, "PhotometricInterpretation MONOCHROME1 where",
                      "(mixed photometric interpretations in series"});
  write_file(victim, good);
  EXPECT_NO_THROW(clrender::read_volume(dir.path().string()));
}

// The fuzz seeds (tests/fuzz/corpus/dicom, made by make_dicom_seeds) are
// series that read (and regression_* inputs that are refused), cut into files as fuzz_dicom.cpp
// cuts them, so the fuzzer starts from inputs that reach the pixels.
TEST(DicomFuzzSeeds, EverySeedReadsAsAVolume) {
  int seeds = 0;
  for (const auto& e :
       fs::directory_iterator(std::string(CLRENDER_SOURCE_DIR) + "/tests/fuzz/corpus/dicom")) {
    SCOPED_TRACE(e.path().string());
    const std::string input = clrender::test::read_file(e.path().string());
    TempDir dir;
    std::size_t start = 0;
    for (int part = 0; start <= input.size(); ++part) {
      std::size_t end = input.find("CLRDCM1\n", start);
      if (end == std::string::npos) end = input.size();
      write_file(dir.file("slice" + std::to_string(part) + ".dcm"),
                 input.substr(start, end - start));
      start = end + 8;
    }
    // regression_* inputs are what a hunt found: refused, cleanly (some
    // with the message they must give: the file, the field, the fault).
    const std::string name = e.path().filename().string();
    if (name.rfind("regression_", 0) == 0) {
      static const std::map<std::string, std::pair<std::string, std::string>> kMessages = {
          {"regression_gdcm_assert_attribute_vr_high_bit.dcm",
           {"slice0.dcm: malformed DICOM at byte ", "(0028,0102) HighBit with VR SS (must be US)"}},
          {"regression_gdcm_assert_attribute_vr_rescale_intercept.dcm",
           {"slice0.dcm: malformed DICOM at byte ",
            "(0028,1052) RescaleIntercept with VR DA (must be DS)"}},
          {"regression_gdcm_assert_pixmap_reader_palette.dcm",
           {"slice1.dcm: PhotometricInterpretation PALETTE COL (only greyscale", ""}},
      };
      const auto expected = kMessages.find(name);
      if (expected != kMessages.end()) {
        expect_input_error([&] { clrender::read_volume(dir.path().string()); },
                           {expected->second.first, expected->second.second});
      } else {
        EXPECT_THROW(clrender::read_volume(dir.path().string()), clrender::InputError);
      }
      continue;
    }
    const Volume v = clrender::read_volume(dir.path().string());
    EXPECT_GE(v.dims().z, 3);
    ++seeds;
  }
  EXPECT_GE(seeds, 6);
}

// --- Real files: Debian's python3-pydicom ships a few (written by GDCM,
// DCMTK and vendors). Skipped without it.

const std::string kPydicom = "/usr/lib/python3/dist-packages/pydicom/data/test_files";

bool have_pydicom() { return fs::exists(kPydicom + "/MR_small.dcm"); }

TEST(DicomRealFiles, RtDoseMultiFrameInEveryEncodingReadsTheSame) {
  if (!have_pydicom()) GTEST_SKIP() << "python3-pydicom is not installed (" << kPydicom << ")";
  const Volume v = clrender::read_volume(kPydicom + "/rtdose.dcm");
  EXPECT_EQ(v.dims(), glm::ivec3(10, 10, 15));
  EXPECT_EQ(v.type(), VoxelType::Float32);  // DoseGridScaling: Gy
  EXPECT_NEAR(v.value_max(), 1.254, 1e-6);  // pydicom: 1254000 stored, scaled by 1e-6
  EXPECT_NEAR(v.spacing().z, 5.0, 1e-9);    // GridFrameOffsetVector 0, 5, 10, ...
  expect_same_volume(clrender::read_volume(kPydicom + "/rtdose_rle.dcm"), v);
  // GDCM 3.0 swaps 32-bit big-endian samples wrongly: refused, not misread.
  expect_input_error([&] { clrender::read_volume(kPydicom + "/rtdose_expb.dcm"); },
                     {"rtdose_expb.dcm", "32-bit samples in the explicit VR big endian"});
}

// MR_small in six encodings (raw little and big endian, implicit VR, RLE,
// JPEG-LS and JPEG 2000 lossless): a two-slice series made of each (the
// second slice a copy, moved along the normal; GDCM's writer keeps the
// encoded pixel data) reads voxel for voxel as the raw one.
TEST(DicomRealFiles, MrSmallInEveryEncodingReadsTheSame) {
  if (!have_pydicom()) GTEST_SKIP() << "python3-pydicom is not installed (" << kPydicom << ")";
  const auto series_of = [](const std::string& name, TempDir& dir) {
    const std::string in = kPydicom + "/" + name;
    // MR_small: ImageOrientationPatient 1\0\0\0\1\0 (normal +z).
    clrender::test::rewrite_dicom_position(in, dir.file("a"), {-83.9063, -91.2, 6.6406},
                                           "1.2.3.9.1");
    clrender::test::rewrite_dicom_position(in, dir.file("b"), {-83.9063, -91.2, 11.6406},
                                           "1.2.3.9.2");
    return clrender::read_volume(dir.path().string());
  };
  TempDir raw_dir;
  const Volume raw = series_of("MR_small.dcm", raw_dir);
  EXPECT_EQ(raw.dims(), glm::ivec3(64, 64, 2));
  EXPECT_EQ(raw.type(), VoxelType::Int16);
  EXPECT_NEAR(raw.spacing().z, 5.0, 1e-9);
  for (const char* f : {"MR_small_bigendian.dcm", "MR_small_implicit.dcm", "MR_small_RLE.dcm",
                        "MR_small_jpeg_ls_lossless.dcm", "MR_small_jp2klossless.dcm"}) {
    SCOPED_TRACE(f);
    TempDir dir;
    expect_same_volume(series_of(f, dir), raw);
  }
}

TEST(DicomRealFiles, CtSmallComesOutInHounsfieldUnitsAndReportsAreRefused) {
  if (!have_pydicom()) GTEST_SKIP() << "python3-pydicom is not installed (" << kPydicom << ")";
  TempDir dir;
  const std::string in = kPydicom + "/CT_small.dcm";
  clrender::test::rewrite_dicom_position(in, dir.file("a"), {-158.135803, -179.035797, -75.699997},
                                         "1.2.3.8.1");
  clrender::test::rewrite_dicom_position(in, dir.file("b"), {-158.135803, -179.035797, -70.699997},
                                         "1.2.3.8.2");
  const Volume v = clrender::read_volume(dir.path().string());
  EXPECT_EQ(v.dims(), glm::ivec3(128, 128, 2));
  EXPECT_EQ(v.type(), VoxelType::Int16);  // signed 16 bit, intercept -1024, all in range
  EXPECT_LT(v.value_min(), -800.0);       // air is about -1000 HU
  EXPECT_GT(v.value_max(), 0.0);
  for (const char* f : {"reportsi.dcm", "rtplan.dcm"}) {
    expect_input_error([&] { clrender::read_volume(kPydicom + "/" + f); },
                       {f, "DICOM object with no image"});
  }
}

}  // namespace
