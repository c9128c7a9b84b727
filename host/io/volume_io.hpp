#pragma once
// Internal helpers shared by the volume readers (NRRD, NIfTI, MetaImage,
// raw): file checks, the size limit, sample conversion and placing a grid
// whose axes are given as world vectors.
#include <clrender/io.hpp>
#include <clrender/volume.hpp>
#include <cstddef>
#include <cstdint>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <memory>
#include <string>
#include <vector>

namespace clrender::io {

// Largest voxel payload a reader agrees to load. Checked from the header
// alone, so a corrupt or hostile size field fails cleanly instead of
// exhausting memory.
constexpr std::uint64_t kMaxVolumeBytes = std::uint64_t(16) << 30;

[[noreturn]] void fail(const std::string& path, const std::string& what);

std::string lower(std::string s);

// `s` without leading and trailing whitespace (spaces, tabs, CR, LF, VT, FF).
std::string trim(const std::string& s);

// Throws InputError unless `path` is a readable, non-empty regular file.
void check_readable_file(const std::string& path);

// Throws InputError naming the size unless every dimension is >= 1 and
// dims * max(file_bytes, stored_bytes) stays within kMaxVolumeBytes. Takes
// 64-bit dimensions so absurd header values are caught before any cast.
void check_volume_size(const std::string& path, const std::uint64_t dims[3],
                       std::uint64_t file_bytes, std::uint64_t stored_bytes,
                       const std::string& type_name);

std::size_t sample_size(SampleType type);

// The voxel type a sample type is stored as: uint8, int16, uint16 and float32
// as they are, everything else float32.
VoxelType stored_type(SampleType type);

// Converts `count` native-endian samples to the stored type; with
// `slope`/`inter` other than 1/0 the result is float32 of slope * v + inter.
std::vector<std::byte> convert_samples(const void* src, std::size_t count, SampleType type,
                                       double slope = 1.0, double inter = 0.0);

// Reverses the bytes of every `size`-byte sample in place.
void swap_bytes(std::byte* data, std::size_t count, std::size_t size);

bool native_is_big_endian();

// Whether the file starts as a DICOM Part 10 file does ("DICM" after the
// 128-byte preamble).
bool looks_like_dicom(const std::string& path);

// Throws InputError naming `path` (of `size` bytes) unless it is a DICOM
// Part 10 file whose every element is well formed, in a transfer syntax
// clrender reads (host/io/dicom_structure.cpp: Debian's GDCM asserts,
// aborting the process, on malformed files).
struct DicomLayout {
  bool big_endian = false;        // explicit VR big endian
  bool encapsulated = false;      // compressed pixel data, in fragments
  bool rle = false;               // RLE Lossless (decoded by clrender, not GDCM)
  bool has_pixels = false;        // a top-level (7FE0,0010)
  std::uint64_t pixel_bytes = 0;  // its length (raw), or the fragments' total
};
DicomLayout check_dicom_structure(const std::string& path, std::uint64_t size);

// The raw-data path that the raw and MetaImage readers share, in three
// steps. read_bytes: exactly `bytes` bytes of `file` from `offset` (errors
// name `path`, the file the user gave, and `file` where it differs); the
// caller has checked the sizes. inflate_bytes: zlib or gzip data (either
// header) inflated to exactly `bytes` bytes; fewer, or a corrupt stream, is
// an error. decode_samples: `count` samples in `order` to the stored type
// (convert_samples).
std::vector<std::byte> read_bytes(const std::string& path, const std::string& file,
                                  std::uint64_t offset, std::uint64_t bytes);
std::vector<std::byte> inflate_bytes(const std::string& path, const std::vector<std::byte>& in,
                                     std::uint64_t bytes);
std::vector<std::byte> decode_samples(std::vector<std::byte> raw, std::size_t count,
                                      SampleType type, ByteOrder order);

// Voxels on their way into a Volume, which uses them in place
// (Volume's shared-pointer constructor): `data` points at `size` bytes.
struct Voxels {
  std::shared_ptr<const std::byte> data;
  std::size_t size = 0;
  static Voxels from(std::vector<std::byte> bytes);  // the vector moved into the block
};

// `bytes` bytes of page-aligned, uninitialised memory (freed with the last
// shared_ptr): voxels in it reach a CPU device without another copy
// (CL_MEM_USE_HOST_PTR, Renderer::set_volume). Throws InputError naming
// `path` when the memory cannot be had.
std::shared_ptr<std::byte> allocate_voxels(const std::string& path, std::size_t bytes);

// The voxel data of an uncompressed file read once, straight into voxel
// memory: exactly `count` samples of `type` in `order` at `offset` of the
// open descriptor `fd` (the file `file`, named in errors beside `path`
// where it differs), swapped to native order in place and converted to
// the stored type (stored_type) only where that differs. The caller has
// checked the sizes. This is the loading path of raw, NRRD raw and
// uncompressed NIfTI: one read, no zero-filling, no copy.
Voxels read_voxels(const std::string& path, const std::string& file, int fd, std::uint64_t offset,
                   std::size_t count, SampleType type, ByteOrder order);
// The same, opening `file` itself.
Voxels read_voxels(const std::string& path, const std::string& file, std::uint64_t offset,
                   std::size_t count, SampleType type, ByteOrder order);

// A grid in world space: voxel (i, j, k) sits at origin + axes * (i, j, k);
// column a of `axes` is voxel axis a's step.
struct GridPlacement {
  glm::dmat3 axes{1.0};
  glm::dvec3 origin{0.0};
};

// Builds the Volume. When every axis is parallel to a distinct world axis,
// voxels are permuted and flipped so the Volume's x, y, z are the world's
// with positive spacing and the true world origin; otherwise a one-line
// warning goes to `log` (detail::warn) and the axes' lengths become the spacing. `field`
// names the orientation in messages (e.g. "sform"). Errors from Volume's own
// checks are reworded to name `path`.
Volume place_volume(const std::string& path, const std::string& field, glm::ivec3 dims,
                    const GridPlacement& placement, VoxelType type, Voxels data, Log* log);
Volume place_volume(const std::string& path, const std::string& field, glm::ivec3 dims,
                    const GridPlacement& placement, VoxelType type, std::vector<std::byte> data,
                    Log* log);

}  // namespace clrender::io
