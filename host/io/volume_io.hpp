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
#include <optional>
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

// Whether a sample type is stored as it is (uint8, int16, uint16, float32).
bool kept_as_stored(SampleType type);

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

// A grid in world space: voxel (i, j, k) sits at origin + axes * (i, j, k);
// column a of `axes` is voxel axis a's step.
struct GridPlacement {
  glm::dmat3 axes{1.0};
  glm::dvec3 origin{0.0};
};

// An open file, closed with its owner.
class FileHandle {
 public:
  FileHandle() = default;
  explicit FileHandle(int fd) : fd_(fd) {}
  FileHandle(FileHandle&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  FileHandle& operator=(FileHandle&& o) noexcept;
  FileHandle(const FileHandle&) = delete;
  FileHandle& operator=(const FileHandle&) = delete;
  ~FileHandle();
  int get() const { return fd_; }

 private:
  int fd_ = -1;
};

// Where the voxels of an uncompressed file lie and how its grid is placed:
// what the headers of raw, NRRD (raw encoding, one data file) and NIfTI
// files yield, so that whole reads and box reads take one description of
// the data. The file holds dims.x * dims.y * dims.z samples of `type` in
// `order` from `offset`, x fastest; the caller has checked that they are
// all there.
struct VoxelFile {
  std::string file;  // the data file (named in errors beside the path where it differs)
  FileHandle fd;     // open on it
  std::uint64_t offset = 0;
  glm::ivec3 dims{0};  // in file order
  SampleType type = SampleType::UInt8;
  ByteOrder order = ByteOrder::Little;
  GridPlacement placement;
  std::string field;  // names the placement in messages (place_volume)
};

// `file` opened for reading; errors name `path` and `file` where it differs.
FileHandle open_data_file(const std::string& path, const std::string& file);

// The grid read_voxel_file gives: the file's placed into world axes
// (place_volume, which warns into `log`), of the stored type (stored_type).
VolumeGrid voxel_file_grid(const std::string& path, const VoxelFile& f, Log* log);

// The whole volume: one read straight into voxel memory (no zero-filling,
// no copy), swapped to native order in place and converted to the stored
// type only where that differs, then placed (place_volume).
Volume read_voxel_file(const std::string& path, const VoxelFile& f, Log* log);

// The voxels of `box` (voxel indices of voxel_file_grid's grid, in world
// axes) as a Volume::part equal voxel for voxel to read_voxel_file's: the
// box is mapped back into the file's axes (a permuted or flipped grid's
// box is a box of the file too) and read with one pread per contiguous run
// of the file, nothing outside it.
Volume read_voxel_file_part(const std::string& path, const VoxelFile& f, VoxelBox box, Log* log);

// The VoxelFile of a NIfTI or NRRD file read_nifti or read_nrrd reads so
// (uncompressed, one data file, a type stored as it is, unscaled), after
// every check of its header the whole read makes; std::nullopt and the
// reason in `why_not` for the rest. NRRD's warnings go to `log`.
std::optional<VoxelFile> nifti_voxel_file(const std::string& path, std::string* why_not);
std::optional<VoxelFile> nrrd_voxel_file(const std::string& path, Log* log, std::string* why_not);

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
