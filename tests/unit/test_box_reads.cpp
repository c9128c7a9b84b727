// Box reads (volume_grid, load_volume_part; host/io/volume_io.cpp): for
// every format that allows them, a part read of a box must equal the whole
// read voxel for voxel, with the whole's geometry and type, also where the
// reader permutes and flips the file's grid into world axes, swaps bytes
// or converts samples; the formats and cases that do not allow them are
// refused by volume_grid (std::nullopt) and load_volume_part (InputError).
// Every file is written by the test itself.
#include <gtest/gtest.h>
#include <teem/nrrd.h>

#include <array>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/log.hpp>
#include <clrender/scene.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <glm/vector_relational.hpp>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "dicom_writer.hpp"
#include "nifti_test_util.hpp"
#include "volume_test_util.hpp"

using clrender::ByteOrder;
using clrender::SampleType;
using clrender::Scene;
using clrender::Volume;
using clrender::VolumeGrid;
using clrender::VoxelBox;
using clrender::VoxelType;
using clrender::test::bytes_of;
using clrender::test::expect_input_error;
using clrender::test::NiftiPtr;
using clrender::test::set_flipping_qform;
using clrender::test::TempDir;
using clrender::test::write_file;
using clrender::test::write_nifti;

namespace {

// The file's grid: every axis 2 more than a multiple of the block (8), so
// that thin 2-voxel boxes at the far faces are aligned as Volume::part
// demands, whatever axis the reader turns it into.
const glm::ivec3 kFile(26, 18, 10);

// A value per file voxel (i, j, k) that tells voxels apart, in range for
// every sample type once mapped by sample_value.
double pattern(int i, int j, int k) { return i + 31 * j + 577 * k; }

using ValueFn = std::function<double(int, int, int)>;

template <typename T>
std::string samples_as(const ValueFn& value, glm::ivec3 n, bool big_endian) {
  std::vector<T> v;
  v.reserve(std::size_t(n.x) * n.y * n.z);
  for (int k = 0; k < n.z; ++k)
    for (int j = 0; j < n.y; ++j)
      for (int i = 0; i < n.x; ++i) v.push_back(T(value(i, j, k)));
  return bytes_of(v, big_endian);
}

// The pattern fitted to `type` (small types wrap, integers spread out).
ValueFn sample_value(SampleType type) {
  switch (type) {
    case SampleType::Int8:
      return [](int i, int j, int k) { return std::fmod(pattern(i, j, k), 251.0) - 125; };
    case SampleType::UInt8:
      return [](int i, int j, int k) { return std::fmod(pattern(i, j, k), 251.0); };
    case SampleType::Int16:
      return [](int i, int j, int k) { return pattern(i, j, k) - 3000; };
    case SampleType::UInt16:
      return [](int i, int j, int k) { return 7 * pattern(i, j, k); };
    case SampleType::Int32:
    case SampleType::Int64:
      return [](int i, int j, int k) { return 1000 * pattern(i, j, k) - 2000000; };
    case SampleType::UInt32:
    case SampleType::UInt64:
      return [](int i, int j, int k) { return 1000 * pattern(i, j, k); };
    case SampleType::Float32:
      return [](int i, int j, int k) { return 0.25 * pattern(i, j, k) - 100; };
    case SampleType::Float64:
      return [](int i, int j, int k) { return 0.1 * pattern(i, j, k) - 300; };
  }
  return pattern;
}

// The file's samples of `type` in the given byte order, values from `value`.
std::string samples(SampleType type, bool big_endian, const ValueFn& value, glm::ivec3 n = kFile) {
  switch (type) {
    case SampleType::Int8:
      return samples_as<std::int8_t>(value, n, big_endian);
    case SampleType::UInt8:
      return samples_as<std::uint8_t>(value, n, big_endian);
    case SampleType::Int16:
      return samples_as<std::int16_t>(value, n, big_endian);
    case SampleType::UInt16:
      return samples_as<std::uint16_t>(value, n, big_endian);
    case SampleType::Int32:
      return samples_as<std::int32_t>(value, n, big_endian);
    case SampleType::UInt32:
      return samples_as<std::uint32_t>(value, n, big_endian);
    case SampleType::Int64:
      return samples_as<std::int64_t>(value, n, big_endian);
    case SampleType::UInt64:
      return samples_as<std::uint64_t>(value, n, big_endian);
    case SampleType::Float32:
      return samples_as<float>(value, n, big_endian);
    case SampleType::Float64:
      return samples_as<double>(value, n, big_endian);
  }
  return "";
}
std::string samples(SampleType type, bool big_endian) {
  return samples(type, big_endian, sample_value(type));
}

std::string box_name(const VoxelBox& b) {
  return "box at " + std::to_string(b.lo.x) + "," + std::to_string(b.lo.y) + "," +
         std::to_string(b.lo.z) + " of " + std::to_string(b.dims.x) + "x" +
         std::to_string(b.dims.y) + "x" + std::to_string(b.dims.z);
}

// The aligned stretches (first voxel, count) of an axis of n voxels.
std::vector<std::pair<int, int>> all_stretches(int n) {
  constexpr int K = clrender::BlockRanges::kBlock;
  std::vector<std::pair<int, int>> out;
  for (int lo = 0; lo <= n - 2; lo += K) {
    for (int last = lo + K; last < n - 1 + K; last += K) {
      out.push_back({lo, std::min(last, n - 1) - lo + 1});
    }
  }
  return out;
}

// Boxes of a grid of `n`: every aligned box, or (not `every`) the whole
// grid, a corner, an interior box, a thin 2-voxel slab at each far face, a
// thin far corner and a mixed one.
std::vector<VoxelBox> boxes_of(glm::ivec3 n, bool every) {
  std::vector<VoxelBox> out;
  if (every) {
    for (const auto& x : all_stretches(n.x))
      for (const auto& y : all_stretches(n.y))
        for (const auto& z : all_stretches(n.z))
          out.push_back({{x.first, y.first, z.first}, {x.second, y.second, z.second}});
    return out;
  }
  const glm::ivec3 far = n - 2;  // every axis is 2 more than a multiple of 8
  out.push_back({glm::ivec3(0), n});
  out.push_back({glm::ivec3(0), glm::ivec3(9)});
  out.push_back({glm::ivec3(8), glm::ivec3(9, 9, 2)});  // z may have only 10 voxels
  for (int a = 0; a < 3; ++a) {
    VoxelBox slab{glm::ivec3(0), n};
    slab.lo[a] = far[a];
    slab.dims[a] = 2;
    out.push_back(slab);
  }
  out.push_back({far, glm::ivec3(2)});
  out.push_back({{8, 0, far.z}, {n.x - 8, 9, 2}});
  return out;
}

void expect_same_grid(const VolumeGrid& g, const Volume& v) {
  EXPECT_EQ(g.dims, v.dims());
  EXPECT_EQ(g.spacing, v.spacing());
  EXPECT_EQ(g.origin, v.origin());
  EXPECT_EQ(g.type, v.type());
}

// `part` is the box `box` of `whole`: geometry, type and every voxel.
void expect_part_of(const Volume& whole, const Volume& part, const VoxelBox& box,
                    const std::string& what) {
  ASSERT_EQ(part.dims(), whole.dims()) << what;
  EXPECT_EQ(part.spacing(), whole.spacing()) << what;
  EXPECT_EQ(part.origin(), whole.origin()) << what;
  ASSERT_EQ(part.type(), whole.type()) << what;
  ASSERT_EQ(part.stored().lo, box.lo) << what;
  ASSERT_EQ(part.stored().dims, box.dims) << what;
  ASSERT_EQ(part.bytes().size(),
            std::size_t(box.dims.x) * box.dims.y * box.dims.z * clrender::voxel_size(part.type()))
      << what;
  // Voxel memory (allocate_voxel_memory), as the whole reads use.
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(part.bytes().data()) % 4096, 0u) << what;
  const glm::ivec3 hi = box.lo + box.dims;
  for (int k = box.lo.z; k < hi.z; ++k)
    for (int j = box.lo.y; j < hi.y; ++j)
      for (int i = box.lo.x; i < hi.x; ++i)
        ASSERT_EQ(part.voxel(i, j, k), whole.voxel(i, j, k))
            << what << ": voxel " << i << "," << j << "," << k;
}

// The scene's grid is the whole read's, and every box of it reads as the
// whole read's box.
void expect_box_reads(const Scene& scene, const std::string& what, bool every = false) {
  SCOPED_TRACE(what);
  const Volume whole = clrender::load_volume(scene);
  const std::optional<VolumeGrid> grid = clrender::volume_grid(scene);
  ASSERT_TRUE(grid) << what << ": refused";
  expect_same_grid(*grid, whole);
  for (const VoxelBox& box : boxes_of(whole.dims(), every)) {
    expect_part_of(whole, clrender::load_volume_part(scene, box), box, what + ", " + box_name(box));
  }
}

Scene file_scene(const std::string& path) {
  Scene s;
  s.volume.spec = path;
  return s;
}

Scene raw_scene(const std::string& path, SampleType type, ByteOrder order) {
  Scene s = file_scene(path);
  s.volume.raw_dims = kFile;
  s.volume.raw_type = type;
  s.volume.raw_byte_order = order;
  s.volume.raw_spacing = glm::dvec3(0.5, 1.25, 2.0);
  return s;
}

// volume_grid refuses the scene and load_volume_part says so, naming the
// file and `why`.
void expect_refused(const Scene& scene, const std::string& why) {
  SCOPED_TRACE(scene.volume.spec);
  EXPECT_FALSE(clrender::volume_grid(scene).has_value());
  expect_input_error(
      [&] {
        clrender::load_volume_part(scene, {glm::ivec3(0), glm::ivec3(2)});
      },
      {scene.volume.spec, why});
}

// --- NRRD headers ----------------------------------------------------------

std::string nrrd_header(const std::string& type, const std::string& extra) {
  return "NRRD0004\n# box reads\ntype: " + type + "\ndimension: 3\nsizes: 26 18 10\n" + extra;
}

// File axis i runs along world +y (step 2), j along world -x (step 1.5), k
// along world -z (step 3): the readers turn the grid into world axes.
const char* kNrrdTurned =
    "space dimension: 3\nspace directions: (0,2,0) (-1.5,0,0) (0,0,-3)\nspace origin: (5,6,7)\n";

// --- NIfTI -----------------------------------------------------------------

NiftiPtr new_nifti(int datatype, const std::string& bytes) {
  const std::int64_t dims[8] = {3, kFile.x, kFile.y, kFile.z, 1, 1, 1, 1};
  NiftiPtr n(nifti_make_new_nim(dims, datatype, 1));
  std::memcpy(n->data, bytes.data(), bytes.size());
  n->dx = n->pixdim[1] = 2.f;
  n->dy = n->pixdim[2] = 1.5f;
  n->dz = n->pixdim[3] = 3.f;
  n->qform_code = n->sform_code = 0;
  return n;
}

// The same turn as kNrrdTurned, as an sform (z not flipped here).
void set_turned_sform(nifti_image* n) {
  n->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  const double rows[3][4] = {{0, -1.5, 0, 5}, {2, 0, 0, 6}, {0, 0, 3, 7}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) n->sto_xyz.m[r][c] = rows[r][c];
}

int nifti_datatype(SampleType type) {
  switch (type) {
    case SampleType::UInt8:
      return DT_UINT8;
    case SampleType::Int16:
      return DT_INT16;
    case SampleType::UInt16:
      return DT_UINT16;
    case SampleType::Int32:
      return DT_INT32;
    default:
      return DT_FLOAT32;
  }
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

// --- What box reads hold ---------------------------------------------------

// Every sample type in both byte orders, the converted ones (int8, 32 and
// 64 bits, float64 to float32) per voxel as the whole read converts them;
// every aligned box of two of them.
TEST(BoxReads, RawOfEverySampleTypeAndByteOrder) {
  TempDir dir;
  const SampleType types[] = {SampleType::Int8,   SampleType::UInt8,  SampleType::Int16,
                              SampleType::UInt16, SampleType::Int32,  SampleType::UInt32,
                              SampleType::Int64,  SampleType::UInt64, SampleType::Float32,
                              SampleType::Float64};
  for (const SampleType type : types) {
    for (const bool big : {false, true}) {
      const std::string what = std::string(clrender::to_string(type)) + (big ? " big" : " little");
      const std::string path =
          dir.file(what.substr(0, what.find(' ')) + (big ? "_be" : "_le") + ".raw");
      write_file(path, samples(type, big));
      const Scene s = raw_scene(path, type, big ? ByteOrder::Big : ByteOrder::Little);
      const bool every =
          (type == SampleType::UInt16 && big) || (type == SampleType::Float64 && !big);
      expect_box_reads(s, "raw " + what, every);
    }
  }
}

// spacing_scale scales the grid and the part as it does the whole.
TEST(BoxReads, SpacingScaleScalesGridAndPartAsTheWhole) {
  TempDir dir;
  const std::string path = dir.file("a.nrrd");
  write_file(path, nrrd_header("float", "encoding: raw\nendian: little\n") + kNrrdTurned + "\n" +
                       samples(SampleType::Float32, false));
  Scene s = file_scene(path);
  s.volume.spacing_scale = 2.5;
  expect_box_reads(s, "scaled nrrd");
  EXPECT_EQ(clrender::volume_grid(s)->spacing, glm::dvec3(1.5, 2.0, 3.0) * 2.5);
  s.volume.spacing_scale = -1.0;
  expect_input_error([&] { clrender::volume_grid(s); }, {"spacing-scale"});
}

TEST(BoxReads, NrrdAttachedAndDetachedWithSkipsAndBothByteOrders) {
  TempDir dir;
  const std::pair<const char*, SampleType> types[] = {{"uchar", SampleType::UInt8},
                                                      {"short", SampleType::Int16},
                                                      {"ushort", SampleType::UInt16},
                                                      {"float", SampleType::Float32}};
  for (const auto& [name, type] : types) {
    for (const bool big : {false, true}) {
      const std::string endian = big ? "big" : "little";
      const std::string data = samples(type, big);
      const std::string base = std::string(name) + "_" + endian;
      // Attached, a header of odd length.
      const std::string attached = dir.file(base + ".nrrd");
      write_file(attached,
                 nrrd_header(name, "encoding: raw\nendian: " + endian + "\n#x\n") + "\n" + data);
      expect_box_reads(file_scene(attached), "attached " + base);
      // Attached, turned into world axes.
      const std::string turned = dir.file(base + "_turned.nrrd");
      write_file(turned, nrrd_header(name, "encoding: raw\nendian: " + endian + "\n") +
                             kNrrdTurned + "\n" + data);
      expect_box_reads(file_scene(turned), "turned " + base);
      // Detached, after a line skip and a byte skip.
      const std::string detached = dir.file(base + ".nhdr");
      write_file(detached, nrrd_header(name, "encoding: raw\nendian: " + endian +
                                                 "\nline skip: 2\nbyte skip: 5\n"
                                                 "data file: " +
                                                 base + ".raw\n" + kNrrdTurned));
      write_file(dir.file(base + ".raw"), "one\ntwo\nabcde" + data);
      expect_box_reads(file_scene(detached), "detached " + base, type == SampleType::Int16 && big);
    }
  }
}

TEST(BoxReads, NiftiOneAndTwoWithPermutedAndFlippedForms) {
  TempDir dir;
  for (const SampleType type :
       {SampleType::UInt8, SampleType::Int16, SampleType::UInt16, SampleType::Float32}) {
    for (const int version : {1, 2}) {
      for (const char* form : {"pixdim", "sform", "qform"}) {
        const std::string what = std::string("nifti-") + std::to_string(version) + " " +
                                 clrender::to_string(type) + " " + form;
        const std::string path = dir.file(std::string(clrender::to_string(type)) + "_" +
                                          std::to_string(version) + "_" + form + ".nii");
        NiftiPtr n = new_nifti(nifti_datatype(type),
                               samples(type, !clrender::test::host_is_little_endian()));
        if (std::string(form) == "sform") set_turned_sform(n.get());
        if (std::string(form) == "qform") set_flipping_qform(n.get());
        write_nifti(n.get(), path, version);
        expect_box_reads(file_scene(path), what, type == SampleType::Int16 && version == 2);
      }
    }
  }
}

TEST(BoxReads, NiftiTwoInTheOtherByteOrder) {
  TempDir dir;
  for (const SampleType type : {SampleType::Int16, SampleType::Float32}) {
    const std::string path = dir.file(std::string(clrender::to_string(type)) + "_swapped.nii");
    NiftiPtr n =
        new_nifti(nifti_datatype(type), samples(type, !clrender::test::host_is_little_endian()));
    set_turned_sform(n.get());
    write_nifti(n.get(), path, 2, /*swapped=*/true);
    // The whole read sees the pattern (the file really is swapped and read so).
    const Volume whole = clrender::read_nifti(path);
    const ValueFn value = sample_value(type);
    ASSERT_EQ(whole.voxel(kFile.y - 1, 0, 0), value(0, 0, 0));
    ASSERT_EQ(whole.voxel(kFile.y - 1 - 3, 2, 1), value(2, 3, 1));
    expect_box_reads(file_scene(path), std::string("swapped nifti-2 ") + clrender::to_string(type));
  }
}

// --- Only the box's bytes are read -----------------------------------------

// Every sample outside the box is NaN: the whole read refuses the file,
// the part read of the box never sees one. For a raw file, and for a NIfTI
// turned into world axes, where the box of the file is found through the
// sform (a box found wrongly would read NaNs).
TEST(BoxReads, ReadOnlyTheBoxsBytes) {
  TempDir dir;
  const VoxelBox box{{8, 0, 8}, {9, 9, 2}};
  auto inside = [&](glm::ivec3 w) {
    return glm::all(glm::greaterThanEqual(w, box.lo)) &&
           glm::all(glm::lessThan(w, box.lo + box.dims));
  };
  {
    const std::string path = dir.file("nan.raw");
    write_file(path, samples(SampleType::Float32, false, [&](int i, int j, int k) {
                 return inside({i, j, k}) ? pattern(i, j, k) : kNaN;
               }));
    const Scene s = raw_scene(path, SampleType::Float32, ByteOrder::Little);
    expect_input_error([&] { clrender::load_volume(s); }, {path, "not finite"});
    ASSERT_TRUE(clrender::volume_grid(s));
    const Volume part = clrender::load_volume_part(s, box);
    for (int k = box.lo.z; k < box.lo.z + box.dims.z; ++k)
      for (int j = box.lo.y; j < box.lo.y + box.dims.y; ++j)
        for (int i = box.lo.x; i < box.lo.x + box.dims.x; ++i)
          ASSERT_EQ(part.voxel(i, j, k), pattern(i, j, k));
  }
  {
    // set_turned_sform: file voxel (i, j, k) is world voxel (ny - 1 - j, i, k).
    const std::string path = dir.file("nan.nii");
    const auto world = [](int i, int j, int k) { return glm::ivec3(kFile.y - 1 - j, i, k); };
    NiftiPtr n =
        new_nifti(DT_FLOAT32, samples(SampleType::Float32, !clrender::test::host_is_little_endian(),
                                      [&](int i, int j, int k) {
                                        return inside(world(i, j, k)) ? pattern(i, j, k) : kNaN;
                                      }));
    set_turned_sform(n.get());
    write_nifti(n.get(), path);
    const Scene s = file_scene(path);
    expect_input_error([&] { clrender::load_volume(s); }, {path, "not finite"});
    const Volume part = clrender::load_volume_part(s, box);
    for (int k = 0; k < kFile.z; ++k)
      for (int j = 0; j < kFile.y; ++j)
        for (int i = 0; i < kFile.x; ++i) {
          const glm::ivec3 w = world(i, j, k);
          if (inside(w)) {
            ASSERT_EQ(part.voxel(w.x, w.y, w.z), pattern(i, j, k));
          }
        }
  }
}

// --- Faults and refusals ---------------------------------------------------

// A file that ends before the box does (its header says more): refused,
// naming the file, by the grid and by the part read alike.
TEST(BoxReads, RefusesAFileTruncatedShortOfTheBox) {
  TempDir dir;
  const VoxelBox far{kFile - 2, glm::ivec3(2)};
  const std::string data = samples(SampleType::UInt16, false);
  const std::string cut = data.substr(0, data.size() / 2);
  const std::string raw = dir.file("cut.raw");
  write_file(raw, cut);
  const Scene r = raw_scene(raw, SampleType::UInt16, ByteOrder::Little);
  expect_input_error([&] { clrender::load_volume_part(r, far); }, {raw, "file has"});
  expect_input_error([&] { clrender::volume_grid(r); }, {raw, "file has"});
  const std::string nrrd = dir.file("cut.nrrd");
  write_file(nrrd, nrrd_header("ushort", "encoding: raw\nendian: little\n") + "\n" + cut);
  expect_input_error([&] { clrender::load_volume_part(file_scene(nrrd), far); },
                     {nrrd, "truncated"});
  const std::string nifti = dir.file("cut.nii");
  write_nifti(new_nifti(DT_UINT16, data).get(), nifti);
  const std::string whole = clrender::test::read_file(nifti);
  write_file(nifti, whole.substr(0, whole.size() - data.size() / 2));
  expect_input_error([&] { clrender::load_volume_part(file_scene(nifti), far); },
                     {nifti, "truncated data"});
}

TEST(BoxReads, RefusesBoxesVolumePartRefusesNamingTheFile) {
  TempDir dir;
  const std::string path = dir.file("a.raw");
  write_file(path, samples(SampleType::UInt8, false));
  const Scene s = raw_scene(path, SampleType::UInt8, ByteOrder::Little);
  for (const VoxelBox& box : {VoxelBox{{4, 0, 0}, {9, 9, 9}}, VoxelBox{{0, 0, 0}, {10, 9, 9}},
                              VoxelBox{{0, 0, 0}, {9, 9, 11}}, VoxelBox{{0, 16, 0}, {9, 1, 9}},
                              VoxelBox{{-8, 0, 0}, {9, 9, 9}}}) {
    expect_input_error([&] { clrender::load_volume_part(s, box); },
                       {path, "volume part: axis", "multiple of 8"});
  }
}

// Compressed data, conversions teem or niftilib make, scaling, MetaImage,
// DICOM and the built-in fields: no box reads (the whole reads still work).
TEST(BoxReads, RefusesWhatCannotBeReadABoxAtATime) {
  TempDir dir;
  const std::string data16 = samples(SampleType::Int16, !clrender::test::host_is_little_endian());
  const std::string gz = dir.file("a.nii.gz");
  write_nifti(new_nifti(DT_INT16, data16).get(), gz);
  expect_refused(file_scene(gz), "gzip");
  const std::string scaled = dir.file("scaled.nii");
  {
    NiftiPtr n = new_nifti(DT_INT16, data16);
    n->scl_slope = 2.0f;
    write_nifti(n.get(), scaled);
  }
  expect_refused(file_scene(scaled), "scl_slope");
  const std::string int32 = dir.file("int32.nii");
  write_nifti(
      new_nifti(DT_INT32, samples(SampleType::Int32, !clrender::test::host_is_little_endian()))
          .get(),
      int32);
  expect_refused(file_scene(int32), "converted");

  const std::string nrrd_int = dir.file("int.nrrd");
  write_file(nrrd_int, nrrd_header("int", "encoding: raw\nendian: little\n") + "\n" +
                           samples(SampleType::Int32, false));
  expect_refused(file_scene(nrrd_int), "converted");
  const std::string nrrd_gz = dir.file("gz.nrrd");
  {
    std::vector<std::int16_t> values(std::size_t(kFile.x) * kFile.y * kFile.z, 3);
    ::Nrrd* n = nrrdNew();
    ASSERT_EQ(nrrdWrap_va(n, values.data(), nrrdTypeShort, 3u, std::size_t(kFile.x),
                          std::size_t(kFile.y), std::size_t(kFile.z)),
              0);
    NrrdIoState* nio = nrrdIoStateNew();
    ASSERT_EQ(nrrdIoStateEncodingSet(nio, nrrdEncodingGzip), 0);
    ASSERT_EQ(nrrdSave(nrrd_gz.c_str(), n, nio), 0);
    nrrdIoStateNix(nio);
    nrrdNix(n);
  }
  expect_refused(file_scene(nrrd_gz), "gzip");
  const std::string nrrd_hex = dir.file("hex.nrrd");
  write_file(nrrd_hex,
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: hex\n\n"
             "0001020304050607\n");
  expect_refused(file_scene(nrrd_hex), "hex");

  const std::string mha = dir.file("a.mha");
  write_file(mha,
             "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
             "ElementDataFile = LOCAL\n" +
                 std::string(8, '\1'));
  ASSERT_EQ(clrender::load_volume(file_scene(mha)).dims(), glm::ivec3(2));
  expect_refused(file_scene(mha), "MetaImage");

  clrender::test::DicomSeries series;
  const std::string dicom = dir.file("series");
  std::filesystem::create_directories(dicom);
  clrender::test::write_dicom_series(dicom, series);
  ASSERT_EQ(clrender::load_volume(file_scene(dicom)).dims(), series.dims);
  expect_refused(file_scene(dicom), "DICOM");

  const Scene builtin = file_scene("builtin:coulomb:16");
  EXPECT_FALSE(clrender::volume_grid(builtin).has_value());
  expect_input_error(
      [&] {
        clrender::load_volume_part(builtin, {glm::ivec3(0), glm::ivec3(2)});
      },
      {"builtin:coulomb:16", "built-in"});
  // Each refused file still loads whole.
  for (const std::string& p : {gz, scaled, int32, nrrd_int, nrrd_gz, nrrd_hex}) {
    EXPECT_NO_THROW(clrender::load_volume(file_scene(p))) << p;
  }
}

// A grid that is not axis-aligned keeps its file axes (the axes' lengths as
// spacing) in the part as in the whole; the read warns, as the whole read
// does, and the scene's grid leaves the warning to the read.
TEST(BoxReads, RotatedGridsKeepTheFileAxesAndWarnWithTheRead) {
  TempDir dir;
  const std::string path = dir.file("rotated.nii");
  NiftiPtr n =
      new_nifti(DT_INT16, samples(SampleType::Int16, !clrender::test::host_is_little_endian()));
  n->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  const double c = std::cos(0.5), s = std::sin(0.5);
  const double rows[3][4] = {{2 * c, -1.5 * s, 0, 5}, {2 * s, 1.5 * c, 0, 6}, {0, 0, 3, 7}};
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 4; ++col) n->sto_xyz.m[r][col] = rows[r][col];
  write_nifti(n.get(), path);
  std::vector<clrender::LogMessage> seen;
  clrender::set_log_callback([&](const clrender::LogMessage& m) { seen.push_back(m); });
  const std::optional<VolumeGrid> grid = clrender::volume_grid(file_scene(path));
  EXPECT_TRUE(seen.empty()) << "volume_grid warned";
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->dims, kFile);
  EXPECT_NEAR(grid->spacing.x, 2.0, 1e-6);
  const VoxelBox box{{8, 8, 0}, {9, 10, 9}};
  const Volume part = clrender::load_volume_part(file_scene(path), box);
  clrender::set_log_callback({});
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(seen[0].text.find("not axis-aligned"), std::string::npos) << seen[0].text;
  clrender::Log log;
  const Volume whole = clrender::read_nifti(path, {&log});
  EXPECT_EQ(log.messages().size(), 1u);
  expect_part_of(whole, part, box, "rotated");
}
