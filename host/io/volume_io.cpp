// Helpers shared by the volume readers; see volume_io.hpp.
#include "io/volume_io.hpp"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <clrender/error.hpp>
#include <cmath>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <glm/geometric.hpp>
#include <limits>
#include <sstream>

#include "core/voxel_memory.hpp"
#include "core/warn.hpp"

namespace clrender::io {
namespace {

// An off-axis component of an axis vector smaller than this fraction of its
// length is rounding noise from the writer, not a rotation.
constexpr double kAxisAlignedTolerance = 1e-6;

template <typename T>
void convert_as(const void* src, std::size_t count, double slope, double inter, VoxelType out_type,
                std::byte* out) {
  const auto* in = static_cast<const unsigned char*>(src);
  if (out_type != VoxelType::Float32 ||
      (std::is_same_v<T, float> && slope == 1.0 && inter == 0.0)) {
    std::memcpy(out, in, count * sizeof(T));  // kept as stored
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    T v;
    std::memcpy(&v, in + i * sizeof(T), sizeof(T));
    const float f = static_cast<float>(slope * static_cast<double>(v) + inter);
    std::memcpy(out + i * sizeof(float), &f, sizeof(float));
  }
}

void convert_into(const void* src, std::size_t count, SampleType type, double slope, double inter,
                  VoxelType out_type, std::byte* out) {
  switch (type) {
    case SampleType::Int8:
      convert_as<std::int8_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::UInt8:
      convert_as<std::uint8_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::Int16:
      convert_as<std::int16_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::UInt16:
      convert_as<std::uint16_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::Int32:
      convert_as<std::int32_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::UInt32:
      convert_as<std::uint32_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::Int64:
      convert_as<std::int64_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::UInt64:
      convert_as<std::uint64_t>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::Float32:
      convert_as<float>(src, count, slope, inter, out_type, out);
      break;
    case SampleType::Float64:
      convert_as<double>(src, count, slope, inter, out_type, out);
      break;
  }
}

}  // namespace

void fail(const std::string& path, const std::string& what) {
  throw InputError(path + ": " + what);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n\v\f";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(ws) - b + 1);
}

void check_readable_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) {
    if (ec && ec != std::errc::no_such_file_or_directory) {
      fail(path, "cannot read: " + ec.message());
    }
    fail(path, "cannot read: no such file");
  }
  if (fs::is_directory(st)) fail(path, "cannot read: is a directory, not a file");
  if (!fs::is_regular_file(st)) fail(path, "cannot read: not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) fail(path, "cannot read: " + ec.message());
  if (size == 0) fail(path, "cannot read: file is empty");
}

void check_volume_size(const std::string& path, const std::uint64_t dims[3],
                       std::uint64_t file_bytes, std::uint64_t stored_bytes,
                       const std::string& type_name) {
  std::ostringstream size;
  size << dims[0] << "x" << dims[1] << "x" << dims[2] << " " << type_name;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1) fail(path, "size " + size.str() + ": every dimension must be at least 1");
  }
  std::uint64_t bytes = std::max(file_bytes, stored_bytes);
  for (int a = 0; a < 3; ++a) {
    if (bytes > kMaxVolumeBytes / dims[a]) {
      std::ostringstream m;
      m << "size " << size.str() << " voxels exceed the " << (kMaxVolumeBytes >> 30)
        << " GiB limit";
      fail(path, m.str());
    }
    bytes *= dims[a];
  }
}

std::size_t sample_size(SampleType type) {
  switch (type) {
    case SampleType::Int8:
    case SampleType::UInt8:
      return 1;
    case SampleType::Int16:
    case SampleType::UInt16:
      return 2;
    case SampleType::Int32:
    case SampleType::UInt32:
    case SampleType::Float32:
      return 4;
    case SampleType::Int64:
    case SampleType::UInt64:
    case SampleType::Float64:
      return 8;
  }
  return 0;
}

VoxelType stored_type(SampleType type) {
  switch (type) {
    case SampleType::UInt8:
      return VoxelType::UInt8;
    case SampleType::Int16:
      return VoxelType::Int16;
    case SampleType::UInt16:
      return VoxelType::UInt16;
    default:
      return VoxelType::Float32;
  }
}

bool kept_as_stored(SampleType type) {
  return type == SampleType::UInt8 || type == SampleType::Int16 || type == SampleType::UInt16 ||
         type == SampleType::Float32;
}

std::vector<std::byte> convert_samples(const void* src, std::size_t count, SampleType type,
                                       double slope, double inter) {
  const bool scaled = slope != 1.0 || inter != 0.0;
  const VoxelType out_type = scaled ? VoxelType::Float32 : stored_type(type);
  std::vector<std::byte> out(count * voxel_size(out_type));
  convert_into(src, count, type, slope, inter, out_type, out.data());
  return out;
}

void swap_bytes(std::byte* data, std::size_t count, std::size_t size) {
  for (std::size_t i = 0; i < count; ++i) std::reverse(data + i * size, data + (i + 1) * size);
}

bool native_is_big_endian() {
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 0;
}

std::vector<std::byte> read_bytes(const std::string& path, const std::string& file,
                                  std::uint64_t offset, std::uint64_t bytes) {
  const std::string which = file == path ? "" : " '" + file + "'";
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(path, "cannot read data" + which + ": cannot open");
  std::vector<std::byte> out(bytes);
  in.seekg(std::streamoff(offset));
  if (!in || !in.read(reinterpret_cast<char*>(out.data()), std::streamsize(bytes))) {
    fail(path, "cannot read data" + which + ": read error");
  }
  return out;
}

std::vector<std::byte> inflate_bytes(const std::string& path, const std::vector<std::byte>& in,
                                     std::uint64_t bytes) {
  std::vector<std::byte> out(bytes);
  z_stream z{};
  // 15 + 32: zlib or gzip, told apart by the header.
  if (inflateInit2(&z, 15 + 32) != Z_OK) fail(path, "cannot read compressed data: zlib fails");
  // zlib counts in 32-bit units: feed and drain at most 1 GiB at a time.
  constexpr std::uint64_t kChunk = std::uint64_t(1) << 30;
  std::uint64_t in_done = 0, out_done = 0;
  std::string why;
  bool ended = false;
  // Until the stream ends: it must end (its checksum checked) exactly
  // after `bytes` bytes. The last round, with the output full, offers one
  // byte of room to see that nothing more follows.
  std::byte spare;
  while (!ended && why.empty()) {
    if (z.avail_in == 0 && in_done < in.size()) {
      const std::uint64_t n = std::min<std::uint64_t>(kChunk, in.size() - in_done);
      z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data() + in_done));
      z.avail_in = uInt(n);
      in_done += n;
    }
    const bool full = out_done == bytes;
    const std::uint64_t room = full ? 1 : std::min<std::uint64_t>(kChunk, bytes - out_done);
    z.next_out = reinterpret_cast<Bytef*>(full ? &spare : out.data() + out_done);
    z.avail_out = uInt(room);
    const int code = inflate(&z, Z_NO_FLUSH);
    const std::uint64_t made = room - z.avail_out;
    if (full && made > 0) {
      why = "it holds more than the " + std::to_string(bytes) + " bytes the header needs";
      break;
    }
    out_done += made;
    if (code == Z_STREAM_END) {
      ended = true;
    } else if (code == Z_BUF_ERROR && in_done == in.size() && z.avail_in == 0) {
      why = "the stream ends early";
    } else if (code != Z_OK && code != Z_BUF_ERROR) {
      why = z.msg ? z.msg : "zlib error " + std::to_string(code);
    }
  }
  inflateEnd(&z);
  if (ended && out_done < bytes) why = "the stream ends early";
  if (!why.empty()) {
    std::ostringstream m;
    m << "cannot read compressed data: " << why << " (" << out_done << " of " << bytes << " bytes)";
    fail(path, m.str());
  }
  return out;
}

std::vector<std::byte> decode_samples(std::vector<std::byte> raw, std::size_t count,
                                      SampleType type, ByteOrder order) {
  const std::size_t es = sample_size(type);
  if ((order == ByteOrder::Big) != native_is_big_endian() && es > 1) {
    swap_bytes(raw.data(), count, es);
  }
  return convert_samples(raw.data(), count, type);
}

Voxels Voxels::from(std::vector<std::byte> bytes) {
  auto block = std::make_shared<const std::vector<std::byte>>(std::move(bytes));
  return {std::shared_ptr<const std::byte>(block, block->data()), block->size()};
}

std::shared_ptr<std::byte> allocate_voxels(const std::string& path, std::size_t bytes) {
  std::shared_ptr<std::byte> p = detail::allocate_voxel_memory(bytes);
  if (!p) fail(path, "cannot read: out of memory for " + std::to_string(bytes) + " bytes of voxels");
  return p;
}

FileHandle& FileHandle::operator=(FileHandle&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

FileHandle::~FileHandle() {
  if (fd_ >= 0) ::close(fd_);
}

FileHandle open_data_file(const std::string& path, const std::string& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const std::string which = file == path ? "" : " '" + file + "'";
    fail(path, "cannot read data" + which + ": " + std::strerror(errno));
  }
  return FileHandle(fd);
}

namespace {

// How place_volume lays a grid into world axes: voxel axis a runs along
// world axis world_of[a], reversed where flip[a]; `dims`, `spacing` and
// `origin` are the placed grid's. A grid that is not axis-aligned keeps its
// axes (the identity) and the axes' lengths as spacing.
struct WorldAxes {
  int world_of[3] = {0, 1, 2};
  bool flip[3] = {false, false, false};
  glm::ivec3 dims{0};
  glm::dvec3 spacing{1.0}, origin{0.0};

  bool identity() const {
    return world_of[0] == 0 && world_of[1] == 1 && world_of[2] == 2 && !flip[0] && !flip[1] &&
           !flip[2];
  }
};

// Warns into `log` (detail::warn) when the grid is not axis-aligned.
WorldAxes world_axes(const std::string& path, const std::string& field, glm::ivec3 dims,
                     const GridPlacement& placement, Log* log) {
  WorldAxes w;
  w.origin = placement.origin;
  bool aligned = true;
  int used = 0;
  for (int a = 0; a < 3; ++a) {
    const glm::dvec3 v = placement.axes[a];
    const double len = glm::length(v);
    if (!(std::isfinite(len) && len > 0.0)) {
      std::ostringstream m;
      m << field << ": axis " << a << " has length " << len << " (must be finite and > 0)";
      fail(path, m.str());
    }
    w.spacing[a] = len;
    int c_max = 0;
    for (int c = 1; c < 3; ++c) {
      if (std::fabs(v[c]) > std::fabs(v[c_max])) c_max = c;
    }
    for (int c = 0; c < 3; ++c) {
      if (c != c_max && std::fabs(v[c]) > kAxisAlignedTolerance * len) aligned = false;
    }
    if (used & (1 << c_max)) aligned = false;
    used |= 1 << c_max;
    w.world_of[a] = c_max;
    w.flip[a] = v[c_max] < 0.0;
  }
  w.dims = dims;
  if (!aligned) {
    detail::warn(log, path, field + ": not axis-aligned; using the axes' lengths as spacing");
    for (int a = 0; a < 3; ++a) {
      w.world_of[a] = a;
      w.flip[a] = false;
    }
    return w;
  }
  const glm::dvec3 lengths = w.spacing;
  for (int a = 0; a < 3; ++a) {
    const int c = w.world_of[a];
    w.dims[c] = dims[a];
    w.spacing[c] = lengths[a];
    // The first output voxel along c is the last input voxel when flipped.
    if (w.flip[a]) w.origin += placement.axes[a] * double(dims[a] - 1);
  }
  return w;
}

// The voxels `src` of a grid of `dims` (voxel axes, x fastest, `es` bytes
// each) laid out in world axes (`w`), in new voxel memory. `dims` may be a
// box of the grid: a box's voxels move as the whole grid's do.
std::shared_ptr<std::byte> to_world_axes(const std::string& path, const WorldAxes& w,
                                         const std::byte* src, glm::ivec3 dims, std::size_t es) {
  glm::ivec3 out_dims;
  for (int a = 0; a < 3; ++a) out_dims[w.world_of[a]] = dims[a];
  std::shared_ptr<std::byte> out =
      allocate_voxels(path, std::size_t(dims.x) * std::size_t(dims.y) * std::size_t(dims.z) * es);
  // Output stride of each input axis, and where input index 0 lands.
  const std::size_t world_stride[3] = {1, std::size_t(out_dims.x),
                                       std::size_t(out_dims.x) * std::size_t(out_dims.y)};
  std::size_t base = 0;
  std::ptrdiff_t step[3];
  for (int a = 0; a < 3; ++a) {
    const std::size_t stride = world_stride[w.world_of[a]];
    step[a] = w.flip[a] ? -std::ptrdiff_t(stride) : std::ptrdiff_t(stride);
    if (w.flip[a]) base += stride * std::size_t(dims[a] - 1);
  }
  std::size_t in = 0;
  for (int k = 0; k < dims.z; ++k) {
    for (int j = 0; j < dims.y; ++j) {
      std::ptrdiff_t o = std::ptrdiff_t(base) + k * step[2] + j * step[1];
      for (int i = 0; i < dims.x; ++i, ++in, o += step[0]) {
        std::memcpy(out.get() + std::size_t(o) * es, src + in * es, es);
      }
    }
  }
  return out;
}

// Errors from Volume's own checks ("volume: ...") reworded to name `path`.
template <typename Make>
Volume make_volume(const std::string& path, const Make& make) {
  try {
    return make();
  } catch (const InputError& e) {
    std::string what = e.what();
    if (what.rfind("volume: ", 0) == 0) what = what.substr(8);
    fail(path, what);
  }
}

// The samples of the box `box` of f's file grid (file axes), read with
// one pread per contiguous run of the file (the whole grid is one run),
// swapped to native order and converted to the stored type where that
// differs. This is the loading path of raw, NRRD raw and uncompressed
// NIfTI, whole or a box: no zero-filling, no copy where the type is kept.
Voxels read_file_box(const std::string& path, const VoxelFile& f, VoxelBox box) {
  const std::string which = f.file == path ? "" : " '" + f.file + "'";
  const std::size_t es = sample_size(f.type);
  const glm::ivec3 n = box.dims;
  const std::size_t count = std::size_t(n.x) * std::size_t(n.y) * std::size_t(n.z);
  std::shared_ptr<std::byte> raw = allocate_voxels(path, count * es);
  // Runs: rows of the box, whole slices where it spans x, the whole box
  // where it also spans y.
  std::size_t run = std::size_t(n.x);
  int rows = n.y, slices = n.z;
  if (n.x == f.dims.x) {
    run *= std::size_t(n.y);
    rows = 1;
    if (n.y == f.dims.y) {
      run *= std::size_t(n.z);
      slices = 1;
    }
  }
  std::byte* to = raw.get();
  for (int k = 0; k < slices; ++k) {
    for (int j = 0; j < rows; ++j, to += run * es) {
      const std::uint64_t first =
          (std::uint64_t(box.lo.z + k) * std::uint64_t(f.dims.y) + std::uint64_t(box.lo.y + j)) *
              std::uint64_t(f.dims.x) +
          std::uint64_t(box.lo.x);
      const std::uint64_t offset = f.offset + first * es;
      std::size_t done = 0;
      while (done < run * es) {
        // pread moves at most about 2 GiB a call on Linux.
        const std::size_t want = std::min<std::size_t>(run * es - done, std::size_t(1) << 30);
        const ssize_t got = ::pread(f.fd.get(), to + done, want, off_t(offset + done));
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) fail(path, "cannot read data" + which + ": " + std::strerror(errno));
        if (got == 0) {
          fail(path, "cannot read data" + which + ": file ended early (changed while reading?)");
        }
        done += std::size_t(got);
      }
    }
  }
  if ((f.order == ByteOrder::Big) != native_is_big_endian() && es > 1) {
    swap_bytes(raw.get(), count, es);
  }
  if (kept_as_stored(f.type)) return {std::move(raw), count * es};
  const VoxelType type = stored_type(f.type);
  std::shared_ptr<std::byte> out = allocate_voxels(path, count * voxel_size(type));
  convert_into(raw.get(), count, f.type, 1.0, 0.0, type, out.get());
  return {std::move(out), count * voxel_size(type)};
}

}  // namespace

VolumeGrid voxel_file_grid(const std::string& path, const VoxelFile& f, Log* log) {
  const WorldAxes w = world_axes(path, f.field, f.dims, f.placement, log);
  return {w.dims, w.spacing, w.origin, stored_type(f.type)};
}

Volume read_voxel_file(const std::string& path, const VoxelFile& f, Log* log) {
  Voxels data = read_file_box(path, f, VoxelBox{glm::ivec3(0), f.dims});
  return place_volume(path, f.field, f.dims, f.placement, stored_type(f.type), std::move(data),
                      log);
}

Volume read_voxel_file_part(const std::string& path, const VoxelFile& f, VoxelBox box, Log* log) {
  const WorldAxes w = world_axes(path, f.field, f.dims, f.placement, log);
  try {
    Volume::check_part_box(w.dims, box);  // before a byte is read
  } catch (const InputError& e) {
    fail(path, e.what());
  }
  // World axis c of the box is file axis a where world_of[a] == c; a flip
  // counts from the file's far end.
  VoxelBox in_file;
  for (int a = 0; a < 3; ++a) {
    const int c = w.world_of[a];
    in_file.dims[a] = box.dims[c];
    in_file.lo[a] = w.flip[a] ? f.dims[a] - box.lo[c] - box.dims[c] : box.lo[c];
  }
  Voxels data = read_file_box(path, f, in_file);
  const VoxelType type = stored_type(f.type);
  if (!w.identity()) {
    data.data = to_world_axes(path, w, data.data.get(), in_file.dims, voxel_size(type));
  }
  return make_volume(path, [&] {
    return Volume::part(w.dims, w.spacing, w.origin, type, box, std::move(data.data), data.size);
  });
}

Volume place_volume(const std::string& path, const std::string& field, glm::ivec3 dims,
                    const GridPlacement& placement, VoxelType type, std::vector<std::byte> data,
                    Log* log) {
  return place_volume(path, field, dims, placement, type, Voxels::from(std::move(data)), log);
}

Volume place_volume(const std::string& path, const std::string& field, glm::ivec3 dims,
                    const GridPlacement& placement, VoxelType type, Voxels data, Log* log) {
  const WorldAxes w = world_axes(path, field, dims, placement, log);
  if (!w.identity() && dims.x > 0 && dims.y > 0 && dims.z > 0 &&
      data.size == std::size_t(dims.x) * dims.y * dims.z * voxel_size(type)) {
    data.data = to_world_axes(path, w, data.data.get(), dims, voxel_size(type));
  }
  return make_volume(path, [&] {
    return Volume(w.dims, w.spacing, w.origin, type, std::move(data.data), data.size);
  });
}

}  // namespace clrender::io
