#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/volume.hpp>
#include <cmath>
#include <cstring>
#include <limits>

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
