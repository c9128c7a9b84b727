#include <clrender/error.hpp>
#include <clrender/volume.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

namespace clrender {
namespace {

template <typename T>
double load(const std::byte* data, std::size_t index) {
  T v;
  std::memcpy(&v, data + index * sizeof(T), sizeof(T));
  return static_cast<double>(v);
}

double load_voxel(VoxelType type, const std::byte* data, std::size_t index) {
  switch (type) {
    case VoxelType::UInt8:
      return load<std::uint8_t>(data, index);
    case VoxelType::Int16:
      return load<std::int16_t>(data, index);
    case VoxelType::UInt16:
      return load<std::uint16_t>(data, index);
    case VoxelType::Float32:
      return load<float>(data, index);
  }
  return 0.0;
}

}  // namespace

std::size_t voxel_size(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8:
      return 1;
    case VoxelType::Int16:
    case VoxelType::UInt16:
      return 2;
    case VoxelType::Float32:
      return 4;
  }
  return 0;
}

const char* to_string(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8:
      return "uint8";
    case VoxelType::Int16:
      return "int16";
    case VoxelType::UInt16:
      return "uint16";
    case VoxelType::Float32:
      return "float32";
  }
  return "?";
}

Volume::Volume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
               std::vector<std::byte> data)
    : dims_(dims), spacing_(spacing), origin_(origin), type_(type), size_(data.size()) {
  // The vector moved into a shared block; the pointer aliases its bytes.
  auto block = std::make_shared<const std::vector<std::byte>>(std::move(data));
  data_ = std::shared_ptr<const std::byte>(block, block->data());
  validate_and_measure();
}

Volume::Volume(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
               std::shared_ptr<const std::byte> data, std::size_t size)
    : dims_(dims),
      spacing_(spacing),
      origin_(origin),
      type_(type),
      data_(std::move(data)),
      size_(size) {
  validate_and_measure();
}

void Volume::validate_and_measure() {
  const glm::ivec3 dims = dims_;
  const glm::dvec3 spacing = spacing_, origin = origin_;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 2) {
      std::ostringstream m;
      m << "volume: dimension " << a << " is " << dims[a] << " (each axis needs at least 2 voxels)";
      throw InputError(m.str());
    }
    if (!(std::isfinite(spacing[a]) && spacing[a] > 0.0)) {
      std::ostringstream m;
      m << "volume: spacing " << a << " is " << spacing[a] << " (must be finite and > 0)";
      throw InputError(m.str());
    }
    if (!std::isfinite(origin[a])) throw InputError("volume: origin is not finite");
  }
  const std::size_t expected = voxel_count() * voxel_size(type_);
  if (size_ != expected || (size_ > 0 && !data_)) {
    std::ostringstream m;
    m << "volume: " << (data_ ? size_ : 0) << " bytes of data for " << dims.x << "x" << dims.y
      << "x" << dims.z << " " << to_string(type_) << " voxels (expected " << expected << ")";
    throw InputError(m.str());
  }
  value_min_ = std::numeric_limits<double>::infinity();
  value_max_ = -value_min_;
  const std::size_t n = voxel_count();
  for (std::size_t i = 0; i < n; ++i) {
    double v = load_voxel(type_, data_.get(), i);
    if (!std::isfinite(v)) {
      std::ostringstream m;
      const std::size_t nx = std::size_t(dims.x), ny = std::size_t(dims.y);
      m << "volume: voxel " << i << " (x " << i % nx << ", y " << i / nx % ny << ", z "
        << i / (nx * ny) << ") = " << v
        << " is not finite (NaN and infinity are refused; the first is named)";
      throw InputError(m.str());
    }
    value_min_ = std::min(value_min_, v);
    value_max_ = std::max(value_max_, v);
  }
}

Volume Volume::from_floats(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin,
                           const std::vector<float>& values) {
  std::vector<std::byte> bytes(values.size() * sizeof(float));
  if (!values.empty()) std::memcpy(bytes.data(), values.data(), bytes.size());
  return Volume(dims, spacing, origin, VoxelType::Float32, std::move(bytes));
}

Volume Volume::from_field(const ProceduralField& field, int n) {
  if (n < 2 || n > 2048) {
    throw InputError("built-in field " + std::string(field.name()) + ": grid size " +
                     std::to_string(n) + " outside [2, 2048]");
  }
  const glm::dvec3 lo = field.domain_lo(), hi = field.domain_hi();
  const glm::dvec3 spacing = (hi - lo) / double(n - 1);
  std::vector<float> values(std::size_t(n) * n * n);
  std::size_t idx = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        values[idx++] = float(field.value(lo + glm::dvec3(i, j, k) * spacing));
  Volume v = from_floats(glm::ivec3(n), spacing, lo, values);
  v.field_ = field;
  return v;
}

std::size_t Volume::voxel_count() const {
  return std::size_t(dims_.x) * std::size_t(dims_.y) * std::size_t(dims_.z);
}

double Volume::voxel(int i, int j, int k) const {
  std::size_t index = (std::size_t(k) * dims_.y + j) * dims_.x + i;
  return load_voxel(type_, data_.get(), index);
}

glm::dvec3 Volume::box_max() const { return origin_ + glm::dvec3(dims_ - 1) * spacing_; }

Volume Volume::scaled(double k) const {
  if (!(std::isfinite(k) && k > 0.0)) {
    throw InputError("spacing scale " + std::to_string(k) + " must be finite and > 0");
  }
  Volume v = *this;
  v.spacing_ *= k;
  v.origin_ *= k;
  return v;
}

}  // namespace clrender
