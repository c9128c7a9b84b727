// NIfTI-1 and NIfTI-2 volumes (.nii, .nii.gz) through niftilib's nifti2_io
// (libnifti2), which reads both headers into one image with 64-bit sizes
// and double-precision transforms. (libniftiio, the NIfTI-1-only library,
// exports the same symbol names: a program links one or the other.)
#include <nifti2_io.h>
#include <zlib.h>

#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <vector>

#include "io/volume_io.hpp"

namespace clrender {
namespace {

constexpr int kNifti1HeaderBytes = 348;
constexpr int kNifti2HeaderBytes = 540;
// Sizes beyond this are refused before anything is allocated (the grid is
// indexed with int; the 16 GiB volume limit is checked after).
constexpr std::int64_t kMaxDim = std::int64_t(1) << 30;

// niftilib keeps its verbosity in process-wide state.
std::mutex& nifti_mutex() {
  static std::mutex m;
  return m;
}

// niftilib prints its own errors to stderr; this reader reports in its own
// words, so niftilib stays quiet while it works.
class QuietNifti {
 public:
  QuietNifti() { nifti_set_debug_level(0); }
  ~QuietNifti() { nifti_set_debug_level(1); }  // niftilib's default
  QuietNifti(const QuietNifti&) = delete;
  QuietNifti& operator=(const QuietNifti&) = delete;
};

struct NiftiDeleter {
  void operator()(nifti_image* n) const { nifti_image_free(n); }
};

std::int32_t swapped(std::int32_t v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  u = (u >> 24) | ((u >> 8) & 0xff00u) | ((u << 8) & 0xff0000u) | (u << 24);
  std::memcpy(&v, &u, 4);
  return v;
}

// The voxel sizes as the file holds them: niftilib replaces bad ones.
struct RawPixdim {
  double v[4];
};

std::int64_t swapped64(std::int64_t v) {
  std::uint64_t u;
  std::memcpy(&u, &v, 8);
  std::uint64_t r = 0;
  for (int b = 0; b < 8; ++b) r = (r << 8) | ((u >> (8 * b)) & 0xffu);
  std::memcpy(&v, &r, 8);
  return v;
}

// niftilib's own checks end in a null pointer and nothing said; this looks at
// the first bytes (through zlib, which reads plain files too) to say why.
// NIfTI-1 (sizeof_hdr 348, magic "n+1"/"ni1") and NIfTI-2 (sizeof_hdr 540,
// magic "n+2"/"ni2"), either byte order.
RawPixdim check_nifti_header(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) io::fail(path, "cannot read: cannot open");
  unsigned char header[kNifti2HeaderBytes];
  const int got = gzread(f, header, sizeof header);
  gzclose(f);
  if (got < 0) io::fail(path, "cannot read: corrupt gzip stream");
  std::int32_t sizeof_hdr = 0;
  if (got >= 4) std::memcpy(&sizeof_hdr, header, 4);
  const bool v2 = sizeof_hdr == kNifti2HeaderBytes || swapped(sizeof_hdr) == kNifti2HeaderBytes;
  const int need = v2 ? kNifti2HeaderBytes : kNifti1HeaderBytes;
  if (got < need) {
    std::ostringstream m;
    m << "truncated header: " << got << " bytes (a NIfTI-" << (v2 ? 2 : 1) << " header has " << need
      << ")";
    io::fail(path, m.str());
  }
  RawPixdim pixdim;
  if (v2) {
    const bool swap = sizeof_hdr != kNifti2HeaderBytes;
    const char* magic = reinterpret_cast<const char*>(header + 4);
    // The signature's last four bytes ("\r\n\032\n") are not required:
    // niftilib writes NIfTI-2 without them.
    if (std::memcmp(magic, "n+2", 4) != 0 && std::memcmp(magic, "ni2", 4) != 0) {
      io::fail(path, "not a NIfTI-2 file (sizeof_hdr 540, but magic is not \"n+2\" or \"ni2\")");
    }
    // dim[0..7] (int64 at byte 16): niftilib takes any value; say which is wrong.
    std::int64_t dim[8];
    std::memcpy(dim, header + 16, sizeof dim);
    if (swap) {
      for (std::int64_t& d : dim) d = swapped64(d);
    }
    if (dim[0] < 1 || dim[0] > 7) {
      io::fail(path, "dim[0] is " + std::to_string(dim[0]) + " (must be 1 to 7)");
    }
    for (int a = 1; a <= dim[0]; ++a) {
      if (dim[a] < 1 || dim[a] > kMaxDim) {
        io::fail(path, "dim[" + std::to_string(a) + "] is " + std::to_string(dim[a]) +
                           " (must be 1 to " + std::to_string(kMaxDim) + ")");
      }
    }
    std::int64_t vox_offset;
    std::memcpy(&vox_offset, header + 168, 8);
    if (swap) vox_offset = swapped64(vox_offset);
    if (magic[1] == '+' &&
        (vox_offset < kNifti2HeaderBytes || vox_offset > (std::int64_t(1) << 40))) {
      io::fail(path, "vox_offset is " + std::to_string(vox_offset) +
                         " (a single-file NIfTI-2 needs at least 540, after the header)");
    }
    constexpr int kPixdimOffset = 104;
    std::memcpy(pixdim.v, header + kPixdimOffset, sizeof pixdim.v);
    if (swap) {
      for (double& d : pixdim.v) {
        std::int64_t bits;
        std::memcpy(&bits, &d, 8);
        bits = swapped64(bits);
        std::memcpy(&d, &bits, 8);
      }
    }
    return pixdim;
  }
  if (sizeof_hdr != kNifti1HeaderBytes && swapped(sizeof_hdr) != kNifti1HeaderBytes) {
    io::fail(path, "not a NIfTI file (sizeof_hdr is neither 348, NIfTI-1, nor 540, NIfTI-2)");
  }
  const char* magic = reinterpret_cast<const char*>(header + 344);
  if (std::memcmp(magic, "n+1", 4) != 0 && std::memcmp(magic, "ni1", 4) != 0) {
    io::fail(path, "not a NIfTI-1 file (magic is not \"n+1\" or \"ni1\")");
  }
  constexpr int kPixdimOffset = 76;
  float raw[4];
  std::memcpy(raw, header + kPixdimOffset, sizeof raw);
  if (sizeof_hdr != kNifti1HeaderBytes) {
    for (float& f : raw) {
      std::int32_t bits;
      std::memcpy(&bits, &f, 4);
      bits = swapped(bits);
      std::memcpy(&f, &bits, 4);
    }
  }
  for (int a = 0; a < 4; ++a) pixdim.v[a] = raw[a];
  return pixdim;
}

// niftilib reads a short gzip stream without complaint, so the bytes are
// counted first: through zlib, which reads plain files too, and which says
// when a gzip stream ends early or is corrupt.
void check_data_size(const std::string& path, const char* data_file, std::uint64_t offset,
                     std::uint64_t need) {
  const auto truncated = [&](std::uint64_t total) {
    std::ostringstream m;
    m << "truncated data: " << (total > offset ? total - offset : 0) << " bytes after vox_offset "
      << offset << " where the header needs " << need;
    io::fail(path, m.str());
  };
  if (nifti_is_gzfile(data_file) == 0) {
    // Uncompressed (niftilib reads it as such): its size says, without
    // reading a box read's file through.
    std::error_code ec;
    const std::uint64_t total = std::filesystem::file_size(data_file, ec);
    if (ec) io::fail(path, std::string("cannot read data file ") + data_file);
    if (total < offset + need) truncated(total);
    return;
  }
  gzFile f = gzopen(data_file, "rb");
  if (!f) io::fail(path, std::string("cannot read data file ") + data_file);
  std::vector<char> buffer(1 << 16);
  std::uint64_t total = 0;
  int got;
  while ((got = gzread(f, buffer.data(), unsigned(buffer.size()))) > 0) total += unsigned(got);
  int code = Z_OK;
  const std::string zlib_error = got < 0 ? gzerror(f, &code) : "";
  gzclose(f);
  if (got < 0) io::fail(path, "cannot read gzip data: " + zlib_error);
  if (total < offset + need) truncated(total);
}

bool sample_type_for(int datatype, SampleType* out) {
  switch (datatype) {
    case DT_INT8:
      *out = SampleType::Int8;
      return true;
    case DT_UINT8:
      *out = SampleType::UInt8;
      return true;
    case DT_INT16:
      *out = SampleType::Int16;
      return true;
    case DT_UINT16:
      *out = SampleType::UInt16;
      return true;
    case DT_INT32:
      *out = SampleType::Int32;
      return true;
    case DT_UINT32:
      *out = SampleType::UInt32;
      return true;
    case DT_INT64:
      *out = SampleType::Int64;
      return true;
    case DT_UINT64:
      *out = SampleType::UInt64;
      return true;
    case DT_FLOAT32:
      *out = SampleType::Float32;
      return true;
    case DT_FLOAT64:
      *out = SampleType::Float64;
      return true;
    default:
      return false;
  }
}

// sform when set, else qform, else the voxel sizes alone (NIfTI's method 1).
io::GridPlacement placement_of(const std::string& path, const nifti_image& n, const RawPixdim& raw,
                               std::string* field) {
  io::GridPlacement p;
  const nifti_dmat44* m = nullptr;
  if (n.sform_code > 0) {
    m = &n.sto_xyz;
    *field = "sform";
  } else {
    // niftilib replaces bad voxel sizes when it builds the qform, so check
    // the ones the file actually holds.
    for (int a = 1; a <= 3; ++a) {
      if (!(std::isfinite(raw.v[a]) && raw.v[a] > 0.0f)) {
        std::ostringstream msg;
        msg << "pixdim[" << a << "] is " << raw.v[a] << " (voxel size must be finite and > 0)";
        io::fail(path, msg.str());
      }
    }
    if (n.qform_code > 0) {
      m = &n.qto_xyz;
      *field = "qform";
    } else {
      *field = "pixdim";
      p.axes = glm::dmat3(n.pixdim[1], 0, 0, 0, n.pixdim[2], 0, 0, 0, n.pixdim[3]);
      return p;
    }
  }
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < 3; ++c) p.axes[a][c] = m->m[c][a];
    p.origin[a] = m->m[a][3];
  }
  return p;
}

// A NIfTI file's header, read by niftilib and checked as read_nifti
// needs it, under niftilib's lock, which is held while this lives (or
// until release()).
class NiftiHeader {
 public:
  explicit NiftiHeader(const std::string& path);
  NiftiHeader(const NiftiHeader&) = delete;
  NiftiHeader& operator=(const NiftiHeader&) = delete;

  // Done with niftilib: frees the image and lets other threads in.
  void release() {
    n_.reset();
    quiet_.reset();
    lock_.unlock();
  }
  nifti_image& image() { return *n_; }

  SampleType type = SampleType::UInt8;
  double slope = 1.0, inter = 0.0;
  VoxelType out_type = VoxelType::UInt8;
  glm::ivec3 grid{0};
  io::GridPlacement placement;
  std::string field;
  bool gz = false;
  // Why the voxels cannot be read as they lie in the file, straight into
  // voxel memory (io::read_voxel_file, whole or a box); empty: they can.
  std::string not_direct;

 private:
  std::unique_lock<std::mutex> lock_;
  std::optional<QuietNifti> quiet_;
  std::unique_ptr<nifti_image, NiftiDeleter> n_;
};

NiftiHeader::NiftiHeader(const std::string& path) {
  io::check_readable_file(path);
  const RawPixdim raw_pixdim = check_nifti_header(path);
  lock_ = std::unique_lock<std::mutex>(nifti_mutex());
  quiet_.emplace();
  n_.reset(nifti_image_read(path.c_str(), 0));
  nifti_image* n = n_.get();
  if (!n) io::fail(path, "cannot read: niftilib rejects the header");

  if (n->ndim < 3) {
    io::fail(path, "is " + std::to_string(n->ndim) + "-D (need a 3-D volume)");
  }
  for (int a = 4; a <= n->ndim; ++a) {
    if (n->dim[a] > 1) {
      std::ostringstream m;
      m << "dim[" << a << "] is " << n->dim[a] << " (need a 3-D volume, not a series)";
      io::fail(path, m.str());
    }
  }
  if (!sample_type_for(n->datatype, &type)) {
    io::fail(path, std::string("datatype ") + nifti_datatype_string(n->datatype) +
                       " is not supported (need a real scalar type)");
  }
  // scl_slope 0 means no scaling; niftilib already turned non-finite values to 0.
  slope = n->scl_slope;
  inter = n->scl_inter;
  if (slope == 0.0) {
    slope = 1.0;
    inter = 0.0;
  }
  const bool scaled = slope != 1.0 || inter != 0.0;
  out_type = scaled ? VoxelType::Float32 : io::stored_type(type);
  const std::uint64_t dims[3] = {std::uint64_t(std::max<std::int64_t>(n->nx, 0)),
                                 std::uint64_t(std::max<std::int64_t>(n->ny, 0)),
                                 std::uint64_t(std::max<std::int64_t>(n->nz, 0))};
  io::check_volume_size(path, dims, io::sample_size(type), voxel_size(out_type),
                        nifti_datatype_string(n->datatype));
  placement = placement_of(path, *n, raw_pixdim, &field);
  grid = glm::ivec3(int(n->nx), int(n->ny), int(n->nz));
  const std::uint64_t need = dims[0] * dims[1] * dims[2] * io::sample_size(type);
  gz = n->iname && nifti_is_gzfile(n->iname) != 0;
  if (n->iname)
    check_data_size(path, n->iname, std::uint64_t(std::max<std::int64_t>(n->iname_offset, 0)),
                    need);
  if (gz) {
    not_direct = "gzip-compressed";
  } else if (scaled) {
    not_direct = "scl_slope and scl_inter scale it";
  } else if (!io::kept_as_stored(type)) {
    not_direct =
        std::string("datatype ") + nifti_datatype_string(n->datatype) + " is converted to float32";
  } else if (!n->iname || n->iname_offset < 0) {
    not_direct = "niftilib gives no data file and offset";
  }
}

// The file's voxels as they lie (header.not_direct empty); releases the
// header's lock.
io::VoxelFile direct_voxel_file(const std::string& path, NiftiHeader& h) {
  io::VoxelFile f;
  f.file = h.image().iname;
  f.offset = std::uint64_t(h.image().iname_offset);
  // niftilib: byteorder 2 is MSB_FIRST (a macro of its private part).
  f.order = h.image().byteorder == 2 ? ByteOrder::Big : ByteOrder::Little;
  f.dims = h.grid;
  f.type = h.type;
  f.placement = h.placement;
  f.field = h.field;
  h.release();
  f.fd = io::open_data_file(path, f.file);
  return f;
}

}  // namespace

Volume read_nifti(const std::string& path, const ReadOptions& options) {
  NiftiHeader h(path);
  if (h.not_direct.empty()) {
    // Uncompressed, stored as it is: read once, straight into voxel memory,
    // not through niftilib's buffer and a copy.
    return io::read_voxel_file(path, direct_voxel_file(path, h), options.log);
  }
  nifti_image* n = &h.image();
  if (nifti_image_load(n) != 0 || !n->data) {
    io::fail(path, h.gz ? "cannot read gzip data: truncated or corrupt"
                        : "cannot read data: truncated or unreadable");
  }
  const std::size_t count = std::size_t(h.grid.x) * std::size_t(h.grid.y) * std::size_t(h.grid.z);
  std::vector<std::byte> data = io::convert_samples(n->data, count, h.type, h.slope, h.inter);
  h.release();
  return io::place_volume(path, h.field, h.grid, h.placement, h.out_type, std::move(data),
                          options.log);
}

namespace io {

std::optional<VoxelFile> nifti_voxel_file(const std::string& path, std::string* why_not) {
  NiftiHeader h(path);
  if (!h.not_direct.empty()) {
    *why_not = h.not_direct;
    return std::nullopt;
  }
  return direct_voxel_file(path, h);
}

}  // namespace io

}  // namespace clrender
