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
                std::vector<std::byte>& out) {
  const auto* in = static_cast<const unsigned char*>(src);
  if (out_type != VoxelType::Float32 ||
      (std::is_same_v<T, float> && slope == 1.0 && inter == 0.0)) {
    std::memcpy(out.data(), in, count * sizeof(T));  // kept as stored
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    T v;
    std::memcpy(&v, in + i * sizeof(T), sizeof(T));
    const float f = static_cast<float>(slope * static_cast<double>(v) + inter);
    std::memcpy(out.data() + i * sizeof(float), &f, sizeof(float));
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

std::vector<std::byte> convert_samples(const void* src, std::size_t count, SampleType type,
                                       double slope, double inter) {
  const bool scaled = slope != 1.0 || inter != 0.0;
  const VoxelType out_type = scaled ? VoxelType::Float32 : stored_type(type);
  std::vector<std::byte> out(count * voxel_size(out_type));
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

Voxels read_voxels(const std::string& path, const std::string& file, int fd, std::uint64_t offset,
                   std::size_t count, SampleType type, ByteOrder order) {
  const std::string which = file == path ? "" : " '" + file + "'";
  const std::size_t es = sample_size(type), bytes = count * es;
  std::shared_ptr<std::byte> raw = allocate_voxels(path, bytes);
  std::size_t done = 0;
  while (done < bytes) {
    // pread moves at most about 2 GiB a call on Linux.
    const std::size_t want = std::min<std::size_t>(bytes - done, std::size_t(1) << 30);
    const ssize_t got = ::pread(fd, raw.get() + done, want, off_t(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) fail(path, "cannot read data" + which + ": " + std::strerror(errno));
    if (got == 0) fail(path, "cannot read data" + which + ": file ended early (changed while reading?)");
    done += std::size_t(got);
  }
  if ((order == ByteOrder::Big) != native_is_big_endian() && es > 1) {
    swap_bytes(raw.get(), count, es);
  }
  // uint8, int16, uint16 and float32 are stored as they are.
  const bool as_is = type == SampleType::UInt8 || type == SampleType::Int16 ||
                     type == SampleType::UInt16 || type == SampleType::Float32;
  if (as_is) {
    return {std::move(raw), bytes};
  }
  return Voxels::from(convert_samples(raw.get(), count, type));
}

Voxels read_voxels(const std::string& path, const std::string& file, std::uint64_t offset,
                   std::size_t count, SampleType type, ByteOrder order) {
  const std::string which = file == path ? "" : " '" + file + "'";
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(path, "cannot read data" + which + ": " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  return read_voxels(path, file, fd, offset, count, type, order);
}

Volume place_volume(const std::string& path, const std::string& field, glm::ivec3 dims,
                    const GridPlacement& placement, VoxelType type, std::vector<std::byte> data,
                    Log* log) {
  return place_volume(path, field, dims, placement, type, Voxels::from(std::move(data)), log);
}

Volume place_volume(const std::string& path, const std::string& field, glm::ivec3 dims,
                    const GridPlacement& placement, VoxelType type, Voxels data, Log* log) {
  glm::dvec3 spacing(1.0), origin = placement.origin;
  int world_of[3] = {0, 1, 2};  // voxel axis a runs along world axis world_of[a]
  bool flip[3] = {false, false, false};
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
    spacing[a] = len;
    int w = 0;
    for (int c = 1; c < 3; ++c) {
      if (std::fabs(v[c]) > std::fabs(v[w])) w = c;
    }
    for (int c = 0; c < 3; ++c) {
      if (c != w && std::fabs(v[c]) > kAxisAlignedTolerance * len) aligned = false;
    }
    if (used & (1 << w)) aligned = false;
    used |= 1 << w;
    world_of[a] = w;
    flip[a] = v[w] < 0.0;
  }
  if (!aligned) {
    detail::warn(log, path, field + ": not axis-aligned; using the axes' lengths as spacing");
  } else {
    glm::ivec3 out_dims;
    glm::dvec3 out_spacing;
    for (int a = 0; a < 3; ++a) {
      const int w = world_of[a];
      out_dims[w] = dims[a];
      out_spacing[w] = spacing[a];
      // The first output voxel along w is the last input voxel when flipped.
      if (flip[a]) origin += placement.axes[a] * double(dims[a] - 1);
    }
    const bool identity = world_of[0] == 0 && world_of[1] == 1 && world_of[2] == 2 && !flip[0] &&
                          !flip[1] && !flip[2];
    if (!identity && dims.x > 0 && dims.y > 0 && dims.z > 0 &&
        data.size == std::size_t(dims.x) * dims.y * dims.z * voxel_size(type)) {
      const std::size_t es = voxel_size(type);
      std::shared_ptr<std::byte> out = allocate_voxels(path, data.size);
      const std::byte* src = data.data.get();
      // Output stride of each input axis, and where input index 0 lands.
      std::size_t out_stride[3];
      const std::size_t world_stride[3] = {1, std::size_t(out_dims.x),
                                           std::size_t(out_dims.x) * out_dims.y};
      std::size_t base = 0;
      std::ptrdiff_t step[3];
      for (int a = 0; a < 3; ++a) {
        out_stride[a] = world_stride[world_of[a]];
        step[a] = flip[a] ? -std::ptrdiff_t(out_stride[a]) : std::ptrdiff_t(out_stride[a]);
        if (flip[a]) base += out_stride[a] * std::size_t(dims[a] - 1);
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
      data.data = std::move(out);
    }
    dims = out_dims;
    spacing = out_spacing;
  }
  try {
    return Volume(dims, spacing, origin, type, std::move(data.data), data.size);
  } catch (const InputError& e) {
    // The Volume names itself "volume: ..."; the user needs the file instead.
    std::string what = e.what();
    if (what.rfind("volume: ", 0) == 0) what = what.substr(8);
    fail(path, what);
  }
}

}  // namespace clrender::io
