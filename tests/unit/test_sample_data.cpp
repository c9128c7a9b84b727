// The real volumes tools/fetch_sample_data.sh fetches from Debian's archive,
// read through clrender and checked against niftilib's own reading (and, for
// the OpenDX raw file, a byte-level decode). Skipped when the files are
// absent; the folder is CLRENDER_SAMPLE_DATA_DIR (environment) or data/ in
// the source tree.
#include <gtest/gtest.h>
#include <nifti2_io.h>

#include <clrender/io.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string sample_path(const std::string& name) {
  const char* env = std::getenv("CLRENDER_SAMPLE_DATA_DIR");
  return (fs::path(env && *env ? env : CLRENDER_SAMPLE_DATA_DIR) / name).string();
}

#define REQUIRE_SAMPLE(var, name)                                                     \
  const std::string var = sample_path(name);                                          \
  if (!fs::exists(var)) {                                                             \
    GTEST_SKIP() << var << " is absent: run bash tools/fetch_sample_data.sh (or set " \
                 << "CLRENDER_SAMPLE_DATA_DIR to the folder holding it)";             \
  }

struct NiftiFree {
  void operator()(nifti_image* n) const { nifti_image_free(n); }
};

std::unique_ptr<nifti_image, NiftiFree> load_with_niftilib(const std::string& path) {
  std::unique_ptr<nifti_image, NiftiFree> n(nifti_image_read(path.c_str(), 1));
  EXPECT_TRUE(n && n->data) << path;
  return n;
}

TEST(SampleData, Colin27T1IsReadAsNiftilibSeesIt) {
  REQUIRE_SAMPLE(path, "ch2.nii.gz");
  const clrender::Volume v = clrender::read_volume(path);
  const auto n = load_with_niftilib(path);
  ASSERT_TRUE(n);
  ASSERT_EQ(n->datatype, DT_UINT8);
  ASSERT_EQ(n->sform_code, NIFTI_XFORM_MNI_152);  // identity axes in MNI space
  EXPECT_EQ(v.type(), clrender::VoxelType::UInt8);
  EXPECT_EQ(v.dims(), glm::ivec3(181, 217, 181));
  EXPECT_EQ(v.spacing(), glm::dvec3(1.0));
  EXPECT_EQ(v.origin(), glm::dvec3(n->sto_xyz.m[0][3], n->sto_xyz.m[1][3], n->sto_xyz.m[2][3]));
  const auto* data = static_cast<const unsigned char*>(n->data);
  std::size_t idx = 0, differ = 0;
  for (int k = 0; k < 181; ++k)
    for (int j = 0; j < 217; ++j)
      for (int i = 0; i < 181; ++i, ++idx) differ += v.voxel(i, j, k) != data[idx];
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(v.value_max(), 200.0);  // a real scan, not zeros
}

TEST(SampleData, KmeansHeadIsPermutedAndFlippedIntoWorldAxes) {
  REQUIRE_SAMPLE(path, "KmeansTest_T1UCharRaw.nii.gz");
  const clrender::Volume v = clrender::read_volume(path);
  const auto n = load_with_niftilib(path);
  ASSERT_TRUE(n);
  ASSERT_EQ(n->datatype, DT_INT16);
  ASSERT_EQ(n->nx, 128);
  ASSERT_EQ(n->ny, 128);
  ASSERT_EQ(n->nz, 62);
  // The sform sends i to -x (step 2), j to +z (step 2), k to +y (step 3).
  const nifti_dmat44& m = n->sto_xyz;
  ASSERT_EQ(m.m[0][0], -2.0f);
  ASSERT_EQ(m.m[2][1], 2.0f);
  ASSERT_EQ(m.m[1][2], 3.0f);
  EXPECT_EQ(v.dims(), glm::ivec3(128, 62, 128));
  EXPECT_EQ(v.spacing(), glm::dvec3(2.0, 3.0, 2.0));
  EXPECT_NEAR(v.origin().x, m.m[0][3] - 2.0 * 127, 1e-4);
  EXPECT_NEAR(v.origin().y, m.m[1][3], 1e-4);
  EXPECT_NEAR(v.origin().z, m.m[2][3], 1e-4);
  const auto* data = static_cast<const std::int16_t*>(n->data);
  std::size_t differ = 0;
  for (int K = 0; K < 128; ++K)
    for (int J = 0; J < 62; ++J)
      for (int I = 0; I < 128; ++I) {
        const int i = 127 - I, j = K, k = J;
        differ += v.voxel(I, J, K) != data[i + 128 * (j + 128 * k)];
      }
  EXPECT_EQ(differ, 0u);
}

TEST(SampleData, OpenDxMriIsBigEndianUint16WithTheSixteenAxisFastest) {
  REQUIRE_SAMPLE(path, "MRI.data");
  clrender::RawLayout layout;
  layout.dims = {16, 128, 128};
  layout.type = clrender::SampleType::UInt16;
  layout.byte_order = clrender::ByteOrder::Big;
  layout.spacing = {2.066667, 1.773153, 1.773153};
  const clrender::Volume v = clrender::read_raw(path, layout);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.size(), 16u * 128 * 128 * 2);
  std::size_t n = 0, differ = 0;
  for (int z = 0; z < 128; ++z)
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 16; ++x, n += 2) {
        const unsigned hi = static_cast<unsigned char>(bytes[n]);
        const unsigned lo = static_cast<unsigned char>(bytes[n + 1]);
        differ += v.voxel(x, y, z) != double(hi * 256 + lo);
      }
  EXPECT_EQ(differ, 0u);
  // OpenDX's own header for the file says so too (row-major, last axis fastest).
  const std::string general = sample_path("mri.general");
  if (fs::exists(general)) {
    std::ifstream g(general);
    const std::string text((std::istreambuf_iterator<char>(g)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("grid = 128x128x16"), std::string::npos) << text;
    EXPECT_NE(text.find("msb"), std::string::npos) << text;
    EXPECT_NE(text.find("unsigned short"), std::string::npos) << text;
  }
}

}  // namespace
