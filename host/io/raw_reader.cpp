// Headerless raw volumes: the layout comes from the caller (--raw-* flags).
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/volume_io.hpp"

namespace clrender {
namespace {

struct SampleName {
  const char* name;
  SampleType type;
};
constexpr SampleName kSampleNames[] = {
    {"int8", SampleType::Int8},       {"uint8", SampleType::UInt8},
    {"int16", SampleType::Int16},     {"uint16", SampleType::UInt16},
    {"int32", SampleType::Int32},     {"uint32", SampleType::UInt32},
    {"int64", SampleType::Int64},     {"uint64", SampleType::UInt64},
    {"float32", SampleType::Float32}, {"float64", SampleType::Float64},
    {"float", SampleType::Float32},   {"double", SampleType::Float64},
};

}  // namespace

SampleType parse_sample_type(const std::string& text, const std::string& what) {
  for (const SampleName& s : kSampleNames) {
    if (text == s.name) return s.type;
  }
  throw InputError(what + ": '" + text +
                   "' is not a sample type (int8, uint8, int16, uint16, int32, uint32, int64, "
                   "uint64, float32, float64)");
}

const char* to_string(SampleType type) {
  for (const SampleName& s : kSampleNames) {
    if (s.type == type) return s.name;
  }
  return "?";
}

namespace {

// The layout checked against the file (whose size must be exactly the
// layout's), as the description whole and box reads share.
io::VoxelFile raw_voxel_file(const std::string& path, const RawLayout& layout) {
  io::check_readable_file(path);
  const std::uint64_t dims[3] = {std::uint64_t(std::max(layout.dims.x, 0)),
                                 std::uint64_t(std::max(layout.dims.y, 0)),
                                 std::uint64_t(std::max(layout.dims.z, 0))};
  const std::size_t es = io::sample_size(layout.type);
  io::check_volume_size(path, dims, es, voxel_size(io::stored_type(layout.type)),
                        to_string(layout.type));
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(layout.spacing[a]) && layout.spacing[a] > 0.0)) {
      std::ostringstream m;
      m << "raw spacing " << a << " is " << layout.spacing[a] << " (must be finite and > 0)";
      io::fail(path, m.str());
    }
  }
  const std::uint64_t need = dims[0] * dims[1] * dims[2] * es;
  std::error_code ec;
  const std::uint64_t have = std::filesystem::file_size(path, ec);
  if (ec) io::fail(path, "cannot read: " + ec.message());
  if (have != need) {
    std::ostringstream m;
    m << "file has " << have << " bytes but " << dims[0] << "x" << dims[1] << "x" << dims[2] << " "
      << to_string(layout.type) << " needs exactly " << need;
    io::fail(path, m.str());
  }
  io::VoxelFile f;
  f.file = path;
  f.fd = io::open_data_file(path, path);
  f.dims = layout.dims;
  f.type = layout.type;
  f.order = layout.byte_order;
  f.placement.axes =
      glm::dmat3(layout.spacing.x, 0, 0, 0, layout.spacing.y, 0, 0, 0, layout.spacing.z);
  f.placement.origin = layout.origin;
  f.field = "raw spacing";
  return f;
}

}  // namespace

Volume read_raw(const std::string& path, const RawLayout& layout, const ReadOptions& options) {
  return io::read_voxel_file(path, raw_voxel_file(path, layout), options.log);
}

VolumeGrid read_raw_grid(const std::string& path, const RawLayout& layout,
                         const ReadOptions& options) {
  return io::voxel_file_grid(path, raw_voxel_file(path, layout), options.log);
}

Volume read_raw_part(const std::string& path, const RawLayout& layout, VoxelBox box,
                     const ReadOptions& options) {
  return io::read_voxel_file_part(path, raw_voxel_file(path, layout), box, options.log);
}

}  // namespace clrender
