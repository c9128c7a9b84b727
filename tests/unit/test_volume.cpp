#include <gtest/gtest.h>

#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/volume.hpp>
#include <cmath>
#include <cstring>
#include <glm/common.hpp>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

using namespace clrender;

TEST(Volume, ComputesValueRangeAndVoxelAccessForEveryType) {
  std::vector<std::uint16_t> raw = {1, 2, 3, 4, 5, 6, 7, 60000};
  std::vector<std::byte> bytes(raw.size() * 2);
  std::memcpy(bytes.data(), raw.data(), bytes.size());
  Volume v({2, 2, 2}, {1, 2, 3}, {0, 0, 0}, VoxelType::UInt16, bytes);
  EXPECT_EQ(v.value_min(), 1.0);
  EXPECT_EQ(v.value_max(), 60000.0);
  EXPECT_EQ(v.voxel(1, 1, 1), 60000.0);
  EXPECT_EQ(v.voxel(0, 1, 0), 3.0);
  EXPECT_EQ(v.box_max(), glm::dvec3(1, 2, 3));

  std::vector<std::int16_t> s = {-5, 0, 0, 0, 0, 0, 0, 7};
  std::memcpy(bytes.data(), s.data(), bytes.size());
  Volume w({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, VoxelType::Int16, bytes);
  EXPECT_EQ(w.value_min(), -5.0);
  EXPECT_EQ(w.value_max(), 7.0);
}

TEST(Volume, RejectsWrongDataSizeBadSpacingAndThinAxes) {
  std::vector<float> eight(8, 1.0f);
  EXPECT_THROW(Volume::from_floats({2, 2, 3}, {1, 1, 1}, {0, 0, 0}, eight), InputError);
  EXPECT_THROW(Volume::from_floats({2, 2, 2}, {1, 0, 1}, {0, 0, 0}, eight), InputError);
  EXPECT_THROW(Volume::from_floats({2, 2, 2}, {1, -1, 1}, {0, 0, 0}, eight), InputError);
  EXPECT_THROW(Volume::from_floats({2, 2, 2}, {1, NAN, 1}, {0, 0, 0}, eight), InputError);
  EXPECT_THROW(Volume::from_floats({1, 8, 1}, {1, 1, 1}, {0, 0, 0}, eight), InputError);
}

TEST(Volume, RefusesNonFiniteVoxels) {
  std::vector<float> v(8, 1.0f);
  v[5] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(Volume::from_floats({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, v), InputError);
  v[5] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(Volume::from_floats({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, v), InputError);
}

TEST(Volume, ScaledMultipliesSpacingAndOrigin) {
  const Volume v = Volume::from_floats({2, 2, 2}, {1, 2, 3}, {-1, 0, 5}, std::vector<float>(8, 0));
  const Volume s = v.scaled(10.0);
  EXPECT_EQ(s.spacing(), glm::dvec3(10, 20, 30));
  EXPECT_EQ(s.origin(), glm::dvec3(-10, 0, 50));
  EXPECT_THROW(v.scaled(0.0), InputError);
  EXPECT_THROW(v.scaled(-2.0), InputError);
}

TEST(Volume, CallerStorageIsUsedInPlaceAndKeptAliveByItsOwner) {
  // The caller's bytes (a numpy array in the Python module): no copy, and
  // the owner's deleter runs once the last copy of the Volume is gone.
  auto values = std::make_shared<std::vector<std::uint8_t>>(
      std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 200});
  int released = 0;
  const std::byte* raw = reinterpret_cast<const std::byte*>(values->data());
  {
    std::shared_ptr<const std::byte> data(raw,
                                          [values, &released](const std::byte*) { ++released; });
    Volume v({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, VoxelType::UInt8, std::move(data), 8);
    EXPECT_EQ(v.bytes().data(), raw);
    EXPECT_EQ(v.bytes().size(), 8u);
    EXPECT_EQ(v.value_max(), 200.0);
    EXPECT_EQ(v.voxel(1, 1, 1), 200.0);
    const Volume copy = v;
    const Volume big = v.scaled(10.0);
    EXPECT_EQ(copy.bytes().data(), raw);
    EXPECT_EQ(big.bytes().data(), raw);
    EXPECT_EQ(released, 0);
  }
  EXPECT_EQ(released, 1);
}

TEST(Volume, CopiesShareTheirVoxels) {
  const Volume v = Volume::from_floats({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, std::vector<float>(8, 3));
  const Volume copy = v;
  EXPECT_EQ(copy.bytes().data(), v.bytes().data());
  EXPECT_EQ(v.scaled(2.0).bytes().data(), v.bytes().data());
}

TEST(Volume, CallerStorageOfTheWrongSizeOrNoneIsRefused) {
  std::vector<std::uint8_t> bytes(8, 1);
  const std::shared_ptr<const std::byte> borrowed(reinterpret_cast<const std::byte*>(bytes.data()),
                                                  [](const std::byte*) {});
  EXPECT_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, VoxelType::UInt8, borrowed, 7), InputError);
  EXPECT_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, VoxelType::UInt16, borrowed, 8), InputError);
  EXPECT_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, VoxelType::UInt8, nullptr, 8), InputError);
}

namespace {

// Block (bx, by, bz)'s range by brute force over its voxels, far faces
// included (BlockRanges).
std::pair<double, double> brute_block(const Volume& v, glm::ivec3 b) {
  const int K = BlockRanges::kBlock;
  const glm::ivec3 lo = b * K, hi = glm::min(lo + K, v.dims() - 1);
  double mn = v.voxel(lo.x, lo.y, lo.z), mx = mn;
  for (int k = lo.z; k <= hi.z; ++k)
    for (int j = lo.y; j <= hi.y; ++j)
      for (int i = lo.x; i <= hi.x; ++i) {
        mn = std::min(mn, v.voxel(i, j, k));
        mx = std::max(mx, v.voxel(i, j, k));
      }
  return {mn, mx};
}

template <typename T>
Volume noisy_volume(glm::ivec3 dims, VoxelType type, unsigned seed, double lo, double hi) {
  std::vector<std::byte> bytes(std::size_t(dims.x) * dims.y * dims.z * sizeof(T));
  std::uint32_t state = seed;
  for (std::size_t i = 0; i < bytes.size() / sizeof(T); ++i) {
    state = state * 1664525u + 1013904223u;
    const T value = T(lo + (hi - lo) * double(state >> 8) / double(1u << 24));
    std::memcpy(bytes.data() + i * sizeof(T), &value, sizeof(T));
  }
  return Volume(dims, {1, 1, 1}, {0, 0, 0}, type, std::move(bytes));
}

void expect_blocks_match_brute_force(const Volume& v, const std::string& what) {
  const BlockRanges& b = v.block_ranges();
  const int K = BlockRanges::kBlock;
  ASSERT_EQ(b.dims, (v.dims() - 2) / K + 1) << what;
  double all_lo = INFINITY, all_hi = -INFINITY;
  for (int z = 0; z < b.dims.z; ++z)
    for (int y = 0; y < b.dims.y; ++y)
      for (int x = 0; x < b.dims.x; ++x) {
        const auto [mn, mx] = brute_block(v, {x, y, z});
        const std::size_t c = (std::size_t(z) * b.dims.y + y) * b.dims.x + x;
        ASSERT_EQ(double(b.lo[c]), double(float(mn))) << what << " block " << x << "," << y << "," << z;
        ASSERT_EQ(double(b.hi[c]), double(float(mx))) << what << " block " << x << "," << y << "," << z;
        all_lo = std::min(all_lo, mn);
        all_hi = std::max(all_hi, mx);
      }
  EXPECT_EQ(v.value_min(), all_lo) << what;
  EXPECT_EQ(v.value_max(), all_hi) << what;
}

}  // namespace

// The block ranges (and the value range) of the one parallel pass, against
// brute force: every type, sizes that are and are not a multiple of the
// block plus one, thin axes, and one volume large enough to be split over
// threads (at least 2^21 voxels).
TEST(Volume, BlockRangesMatchBruteForce) {
  for (const glm::ivec3 dims : {glm::ivec3(2, 2, 2), glm::ivec3(9, 9, 9), glm::ivec3(10, 3, 17),
                                glm::ivec3(33, 8, 2), glm::ivec3(17, 25, 41)}) {
    const std::string d = std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                          std::to_string(dims.z);
    expect_blocks_match_brute_force(noisy_volume<std::uint8_t>(dims, VoxelType::UInt8, 1, 0, 255),
                                    "uint8 " + d);
    expect_blocks_match_brute_force(
        noisy_volume<std::int16_t>(dims, VoxelType::Int16, 2, -30000, 30000), "int16 " + d);
    expect_blocks_match_brute_force(
        noisy_volume<std::uint16_t>(dims, VoxelType::UInt16, 3, 0, 65535), "uint16 " + d);
    expect_blocks_match_brute_force(noisy_volume<float>(dims, VoxelType::Float32, 4, -1e3, 1e3),
                                    "float32 " + d);
  }
  expect_blocks_match_brute_force(
      noisy_volume<std::uint16_t>({130, 129, 127}, VoxelType::UInt16, 5, 0, 65535),
      "uint16 130x129x127 (threaded)");
  expect_blocks_match_brute_force(
      noisy_volume<float>({130, 129, 127}, VoxelType::Float32, 6, -5, 5),
      "float32 130x129x127 (threaded)");
}

// The first non-finite voxel is named also when the pass is split over
// threads, which find them out of order.
TEST(Volume, RefusesNonFiniteVoxelsOfALargeVolumeNamingTheFirst) {
  const glm::ivec3 dims(130, 129, 127);
  std::vector<float> v(std::size_t(dims.x) * dims.y * dims.z, 1.0f);
  const std::size_t first = std::size_t(3) + 5 * 130 + std::size_t(70) * 130 * 129;
  v[first] = std::numeric_limits<float>::infinity();
  v[v.size() - 7] = std::numeric_limits<float>::quiet_NaN();
  try {
    (void)Volume::from_floats(dims, {1, 1, 1}, {0, 0, 0}, v);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("voxel " + std::to_string(first) + " (x 3, y 5, z 70)"),
              std::string::npos)
        << e.what();
  }
}

// --- Volume::part ----------------------------------------------------------

namespace {

// The box `box` of `whole` as a Volume::part (its voxels copied out).
// An axis of n voxels cut at multiples of the block: the stretches share
// their face voxels, as neighbouring parts of a split volume do.
std::vector<std::pair<int, int>> cuts(int n, int every) {
  std::vector<std::pair<int, int>> out;
  for (int lo = 0; lo < n - 1; lo += every)
    out.push_back({lo, std::min(lo + every, n - 1) - lo + 1});
  return out;
}

}  // namespace

TEST(VolumePart, RefusesMisalignedBoxesSayingTheRule) {
  const Volume whole = noisy_volume<std::uint16_t>({26, 18, 10}, VoxelType::UInt16, 7, 0, 60000);
  const std::pair<VoxelBox, std::string> bad[] = {
      {{{4, 0, 0}, {9, 9, 9}}, "axis 0 holds voxels 4 to 12 of 26"},    // lo not a multiple
      {{{0, 0, 0}, {9, 10, 9}}, "axis 1 holds voxels 0 to 9 of 18"},    // last not a multiple
      {{{0, 0, 8}, {9, 9, 3}}, "axis 2 holds voxels 8 to 10 of 10"},    // past the grid
      {{{0, 16, 0}, {9, 1, 9}}, "axis 1 holds voxels 16 to 16 of 18"},  // one voxel
      {{{-8, 0, 0}, {9, 9, 9}}, "axis 0 holds voxels -8 to 0 of 26"},   // before the grid
  };
  for (const auto& [box, what] : bad) {
    try {
      (void)Volume::part(whole.dims(), whole.spacing(), whole.origin(), whole.type(), box, nullptr,
                         0);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("volume part: " + what), std::string::npos) << msg;
      EXPECT_NE(msg.find("from a multiple of 8 to a multiple of 8 or the last voxel"),
                std::string::npos)
          << msg;
    }
    EXPECT_THROW(Volume::check_part_box(whole.dims(), box), InputError) << what;
  }
  // The far faces' thin boxes and the whole grid are aligned.
  EXPECT_NO_THROW(Volume::check_part_box(whole.dims(), {{24, 16, 8}, {2, 2, 2}}));
  EXPECT_NO_THROW(Volume::check_part_box(whole.dims(), {glm::ivec3(0), whole.dims()}));
}

// Each part's blocks sit at the whole's blocks it covers, with the whole's
// ranges there, and are empty elsewhere; the element-wise min of the
// parts' lo and max of their hi is the whole's block ranges, which
// with_ranges then gives every part.
TEST(VolumePart, BlockRangesArePlacedAtTheWholesBlocksAndMergeToTheWholes) {
  constexpr int K = BlockRanges::kBlock;
  const Volume whole = noisy_volume<float>({34, 18, 11}, VoxelType::Float32, 8, -50, 50);
  const BlockRanges& wb = whole.block_ranges();
  const std::size_t count = wb.lo.size();
  auto merged = std::make_shared<BlockRanges>();
  merged->dims = wb.dims;
  merged->lo.assign(count, INFINITY);
  merged->hi.assign(count, -INFINITY);
  double lo = INFINITY, hi = -INFINITY;
  std::vector<Volume> parts;
  for (const auto& x : cuts(whole.dims().x, 16))
    for (const auto& y : cuts(whole.dims().y, 8))
      for (const auto& z : cuts(whole.dims().z, 8)) {
        const VoxelBox box{{x.first, y.first, z.first}, {x.second, y.second, z.second}};
        const Volume p = whole.crop(box);
        ASSERT_TRUE(p.is_part());
        EXPECT_EQ(p.stored().lo, box.lo);
        EXPECT_EQ(p.stored().dims, box.dims);
        EXPECT_EQ(p.dims(), whole.dims());
        for (int k = box.lo.z; k < box.lo.z + box.dims.z; ++k)
          for (int j = box.lo.y; j < box.lo.y + box.dims.y; ++j)
            for (int i = box.lo.x; i < box.lo.x + box.dims.x; ++i)
              ASSERT_EQ(p.voxel(i, j, k), whole.voxel(i, j, k)) << i << "," << j << "," << k;
        const BlockRanges& pb = p.block_ranges();
        ASSERT_EQ(pb.dims, wb.dims);
        const glm::ivec3 b0 = box.lo / K, b1 = (box.lo + box.dims - 2) / K;  // blocks held
        for (int bz = 0; bz < wb.dims.z; ++bz)
          for (int by = 0; by < wb.dims.y; ++by)
            for (int bx = 0; bx < wb.dims.x; ++bx) {
              const std::size_t c = (std::size_t(bz) * wb.dims.y + by) * wb.dims.x + bx;
              const bool held =
                  bx >= b0.x && bx <= b1.x && by >= b0.y && by <= b1.y && bz >= b0.z && bz <= b1.z;
              if (held) {
                ASSERT_EQ(pb.lo[c], wb.lo[c]) << bx << "," << by << "," << bz;
                ASSERT_EQ(pb.hi[c], wb.hi[c]) << bx << "," << by << "," << bz;
              } else {
                ASSERT_EQ(pb.lo[c], INFINITY);
                ASSERT_EQ(pb.hi[c], -INFINITY);
              }
              merged->lo[c] = std::min(merged->lo[c], pb.lo[c]);
              merged->hi[c] = std::max(merged->hi[c], pb.hi[c]);
            }
        lo = std::min(lo, p.value_min());
        hi = std::max(hi, p.value_max());
        parts.push_back(p);
      }
  ASSERT_EQ(parts.size(), 3u * 3 * 2);
  EXPECT_THROW(parts[0].crop(parts[0].stored()), Error) << "crop a part";
  EXPECT_EQ(merged->lo, wb.lo);
  EXPECT_EQ(merged->hi, wb.hi);
  EXPECT_EQ(lo, whole.value_min());
  EXPECT_EQ(hi, whole.value_max());
  const Volume ranged = parts.front().with_ranges(lo, hi, merged);
  EXPECT_EQ(ranged.block_ranges().lo, wb.lo);
  EXPECT_EQ(ranged.value_max(), whole.value_max());
  EXPECT_EQ(ranged.voxel(0, 0, 0), whole.voxel(0, 0, 0));
  auto other = std::make_shared<BlockRanges>(*merged);
  other->dims.x += 1;
  EXPECT_THROW((void)parts.front().with_ranges(lo, hi, other), Error);
}
