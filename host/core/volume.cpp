#include <clrender/error.hpp>
#include <clrender/volume.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <type_traits>
#include <algorithm>

#include "core/parallel_layers.hpp"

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

constexpr std::size_t kNoVoxel = std::numeric_limits<std::size_t>::max();

// What one pass over the voxels finds: the value range, the block ranges
// and the first voxel that is not finite (kNoVoxel: none).
struct Measured {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  std::size_t first_bad = kNoVoxel;
  std::shared_ptr<BlockRanges> blocks;
};

// Whether any of the n floats at `row` is NaN or infinite (exponent all
// ones), as an integer reduction the compiler vectorises.
bool any_not_finite(const float* row, int n) {
  std::uint32_t bad = 0;
  for (int i = 0; i < n; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, row + i, sizeof(bits));
    bad |= std::uint32_t((bits & 0x7f800000u) == 0x7f800000u);
  }
  return bad != 0;
}

// Block layers [bz0, bz1) of `b` from the voxels `v` of a grid of `n`.
// Every voxel row is folded, element by element (vectorised), into the
// column ranges of the one or two block rows (y) that hold it; each block
// row's columns are reduced to its blocks once the layer is done. A layer
// reads its top slice, which the next layer reads again (1/kBlock more).
template <typename T>
void measure_layers(const T* v, glm::ivec3 n, BlockRanges* b, int bz0, int bz1, Measured* out) {
  constexpr int K = BlockRanges::kBlock;
  const std::size_t nx = std::size_t(n.x), nxy = nx * std::size_t(n.y);
  const int bnx = b->dims.x, bny = b->dims.y;
  std::vector<T> col_lo(nx * std::size_t(bny)), col_hi(nx * std::size_t(bny));
  for (int bz = bz0; bz < bz1; ++bz) {
    std::fill(col_lo.begin(), col_lo.end(), std::numeric_limits<T>::max());
    std::fill(col_hi.begin(), col_hi.end(), std::numeric_limits<T>::lowest());
    const int k0 = bz * K, k1 = std::min(k0 + K, n.z - 1);
    for (int k = k0; k <= k1; ++k) {
      for (int j = 0; j < n.y; ++j) {
        const T* row = v + std::size_t(k) * nxy + std::size_t(j) * nx;
        if constexpr (std::is_same_v<T, float>) {
          if (any_not_finite(row, n.x)) {
            int i = 0;
            while (std::isfinite(row[i])) ++i;
            out->first_bad = std::min(out->first_bad, std::size_t(row + i - v));
          }
        }
        // Row j lies in block row j / K, and also in the one below where it
        // is that row's top face.
        const int by1 = std::min(j / K, bny - 1);
        const int by0 = (j % K == 0 && j > 0) ? j / K - 1 : by1;
        for (int by = by0; by <= by1; ++by) {
          T* l = col_lo.data() + std::size_t(by) * nx;
          T* h = col_hi.data() + std::size_t(by) * nx;
          for (std::size_t i = 0; i < nx; ++i) {
            l[i] = std::min(l[i], row[i]);
            h[i] = std::max(h[i], row[i]);
          }
        }
      }
    }
    float* lo = b->lo.data() + std::size_t(bz) * bny * bnx;
    float* hi = b->hi.data() + std::size_t(bz) * bny * bnx;
    for (int by = 0; by < bny; ++by) {
      const T* l = col_lo.data() + std::size_t(by) * nx;
      const T* h = col_hi.data() + std::size_t(by) * nx;
      for (int bx = 0; bx < bnx; ++bx) {
        const int x0 = bx * K, x1 = std::min(x0 + K, n.x - 1);
        T mn = l[x0], mx = h[x0];
        for (int i = x0 + 1; i <= x1; ++i) {
          mn = std::min(mn, l[i]);
          mx = std::max(mx, h[i]);
        }
        lo[std::size_t(by) * bnx + bx] = float(mn);
        hi[std::size_t(by) * bnx + bx] = float(mx);
        out->lo = std::min(out->lo, double(mn));
        out->hi = std::max(out->hi, double(mx));
      }
    }
  }
}

// The pass itself, the block layers split over the cores (one thread for
// small volumes, where starting threads costs more than it saves).
template <typename T>
Measured measure_as(const std::byte* data, glm::ivec3 n) {
  constexpr int K = BlockRanges::kBlock;
  Measured m;
  auto blocks = std::make_shared<BlockRanges>();
  blocks->dims = (n - 2) / K + 1;  // ceil((n - 1) / K)
  const std::size_t count = std::size_t(blocks->dims.x) * blocks->dims.y * blocks->dims.z;
  blocks->lo.resize(count);
  blocks->hi.resize(count);
  const T* v = reinterpret_cast<const T*>(data);
  const std::size_t voxels = std::size_t(n.x) * std::size_t(n.y) * std::size_t(n.z);
  const int layers = blocks->dims.z;
  const int threads = detail::layer_threads(layers, voxels);
  std::vector<Measured> parts(static_cast<std::size_t>(threads));
  detail::for_layer_ranges(layers, threads, [&](int t, int z0, int z1) {
    measure_layers(v, n, blocks.get(), z0, z1, &parts[std::size_t(t)]);
  });
  for (const Measured& p : parts) {
    m.lo = std::min(m.lo, p.lo);
    m.hi = std::max(m.hi, p.hi);
    m.first_bad = std::min(m.first_bad, p.first_bad);
  }
  m.blocks = std::move(blocks);
  return m;
}

Measured measure_voxels(VoxelType type, const std::byte* data, glm::ivec3 n) {
  switch (type) {
    case VoxelType::UInt8:
      return measure_as<std::uint8_t>(data, n);
    case VoxelType::Int16:
      return measure_as<std::int16_t>(data, n);
    case VoxelType::UInt16:
      return measure_as<std::uint16_t>(data, n);
    case VoxelType::Float32:
      return measure_as<float>(data, n);
  }
  return {};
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
    : dims_(dims),
      spacing_(spacing),
      origin_(origin),
      type_(type),
      stored_{glm::ivec3(0), dims},
      size_(data.size()) {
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
      stored_{glm::ivec3(0), dims},
      data_(std::move(data)),
      size_(size) {
  validate_and_measure();
}

Volume Volume::part(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin, VoxelType type,
                    VoxelBox box, std::shared_ptr<const std::byte> data, std::size_t size) {
  // Checked as a whole volume of no voxels, then given its box.
  Volume v(dims, spacing, origin, type, nullptr, 0, NoMeasure{});
  check_part_box(dims, box);
  v.stored_ = box;
  v.data_ = std::move(data);
  v.size_ = size;
  v.validate_and_measure();
  return v;
}

void Volume::check_part_box(glm::ivec3 dims, VoxelBox box) {
  constexpr int K = BlockRanges::kBlock;
  for (int a = 0; a < 3; ++a) {
    // In 64 bits: a box near INT_MAX must not wrap round into the grid.
    const std::int64_t last = std::int64_t(box.lo[a]) + box.dims[a] - 1;
    if (box.lo[a] < 0 || box.dims[a] < 2 || last > dims[a] - 1 || box.lo[a] % K != 0 ||
        (last % K != 0 && last != dims[a] - 1)) {
      std::ostringstream m;
      m << "volume part: axis " << a << " holds voxels " << box.lo[a] << " to " << last
        << " of " << dims[a] << " (at least 2, inside the grid, from a multiple of " << K
        << " to a multiple of " << K << " or the last voxel)";
      throw InputError(m.str());
    }
  }
}

Volume Volume::crop(VoxelBox box) const {
  if (is_part()) throw Error("Volume::crop: a part of a volume (crop the whole)");
  check_part_box(dims_, box);
  const std::size_t es = voxel_size(type_);
  auto bytes = std::make_shared<std::vector<std::byte>>(std::size_t(box.dims.x) * box.dims.y *
                                                        box.dims.z * es);
  std::byte* to = bytes->data();
  const std::size_t row = std::size_t(box.dims.x) * es;
  for (int z = 0; z < box.dims.z; ++z) {
    for (int y = 0; y < box.dims.y; ++y, to += row) {
      const std::size_t from =
          ((std::size_t(box.lo.z + z) * dims_.y + std::size_t(box.lo.y + y)) * dims_.x + box.lo.x) *
          es;
      std::memcpy(to, data_.get() + from, row);
    }
  }
  const std::size_t size = bytes->size();
  return part(dims_, spacing_, origin_, type_, box,
              std::shared_ptr<const std::byte>(bytes, bytes->data()), size);
}

Volume Volume::with_ranges(double value_min, double value_max,
                           std::shared_ptr<const BlockRanges> blocks,
                           std::optional<ProceduralField> field) const {
  if (!blocks || blocks->dims != blocks_->dims ||
      blocks->lo.size() != blocks_->lo.size() || blocks->hi.size() != blocks_->hi.size()) {
    throw Error("Volume::with_ranges: block ranges of another grid");
  }
  Volume v = *this;
  v.value_min_ = value_min;
  v.value_max_ = value_max;
  v.blocks_ = std::move(blocks);
  if (field) v.field_ = field;
  return v;
}

void Volume::check_geometry() const {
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
}

void Volume::validate_and_measure() {
  check_geometry();
  const glm::ivec3 dims = stored_.dims;
  const std::size_t expected =
      std::size_t(dims.x) * std::size_t(dims.y) * std::size_t(dims.z) * voxel_size(type_);
  if (size_ != expected || (size_ > 0 && !data_)) {
    std::ostringstream m;
    m << "volume: " << (data_ ? size_ : 0) << " bytes of data for " << dims.x << "x" << dims.y
      << "x" << dims.z << " " << to_string(type_) << " voxels (expected " << expected << ")";
    throw InputError(m.str());
  }
  const Measured m = measure_voxels(type_, data_.get(), dims);
  if (m.first_bad != kNoVoxel) {
    std::ostringstream msg;
    const std::size_t i = m.first_bad, nx = std::size_t(dims.x), ny = std::size_t(dims.y);
    const glm::ivec3 at = stored_.lo + glm::ivec3(int(i % nx), int(i / nx % ny), int(i / (nx * ny)));
    const std::size_t whole = (std::size_t(at.z) * dims_.y + at.y) * dims_.x + at.x;
    msg << "volume: voxel " << whole << " (x " << at.x << ", y " << at.y << ", z " << at.z
        << ") = " << load_voxel(type_, data_.get(), i)
        << " is not finite (NaN and infinity are refused; the first is named)";
    throw InputError(msg.str());
  }
  value_min_ = m.lo;
  value_max_ = m.hi;
  if (!is_part()) {
    blocks_ = m.blocks;
    return;
  }
  // A part's blocks are whole blocks of the grid (Volume::part's
  // alignment): placed there, the others empty.
  auto whole = std::make_shared<BlockRanges>();
  whole->dims = (dims_ - 2) / BlockRanges::kBlock + 1;
  const std::size_t count = std::size_t(whole->dims.x) * whole->dims.y * whole->dims.z;
  whole->lo.assign(count, std::numeric_limits<float>::infinity());
  whole->hi.assign(count, -std::numeric_limits<float>::infinity());
  const glm::ivec3 d = m.blocks->dims, at = stored_.lo / BlockRanges::kBlock;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x) {
        const std::size_t from = (std::size_t(z) * d.y + y) * d.x + x;
        const std::size_t to =
            (std::size_t(z + at.z) * whole->dims.y + (y + at.y)) * whole->dims.x + (x + at.x);
        whole->lo[to] = m.blocks->lo[from];
        whole->hi[to] = m.blocks->hi[from];
      }
  blocks_ = std::move(whole);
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
  const glm::ivec3 n = stored_.dims, at = glm::ivec3(i, j, k) - stored_.lo;
  std::size_t index = (std::size_t(at.z) * n.y + at.y) * n.x + at.x;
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
