#pragma once
/// \file io.hpp
/// Reading volumes and transfer functions, writing images. Every function
/// throws InputError with one line naming the file, the field and the fault.

#include <clrender/image.hpp>
#include <clrender/log.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <cstdint>
#include <glm/vec4.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace clrender {

/// What every volume reader takes besides the file.
struct ReadOptions {
  /// Where warnings go (a file read with a doubt, e.g. a rotated grid);
  /// nullptr: to the callback of set_log_callback. Must outlive the call.
  Log* log = nullptr;
  /// DICOM: the SeriesInstanceUID to read when a folder holds several
  /// series (empty: the folder must hold one); ignored by other formats.
  std::string series = {};
};

/// Reads a volume, choosing the reader by extension: .nrrd, .nhdr (NRRD),
/// .nii, .nii.gz (NIfTI-1 or NIfTI-2), .mhd, .mha (MetaImage), .dcm, .dicom, .ima
/// (DICOM); a folder, or a file that starts as DICOM files do, is DICOM.
/// Raw files need their layout: read_raw. The readers may run on several
/// threads at once.
Volume read_volume(const std::string& path, const ReadOptions& options = {});

/// DICOM through GDCM: a folder of files (one series, or
/// ReadOptions::series picks one), or one file (a multi-frame image, or one
/// slice of a series gathered from its folder). Slices are ordered by
/// ImagePositionPatient along the slice normal and must be evenly spaced;
/// the grid is placed in patient coordinates (LPS) as world coordinates,
/// axis-aligned grids permuted and flipped into world axes as for NIfTI.
/// RescaleSlope/Intercept are applied: int16 when every rescaled value is
/// an integer that fits (CT in Hounsfield units), else float32; unscaled
/// uint8, int16 and uint16 are kept, other types become float32. Greyscale
/// only. Files that are not DICOM, and DICOM objects without an image, are
/// skipped with a warning.
Volume read_dicom(const std::string& path, const ReadOptions& options = {});

/// Sample types of raw files.
enum class SampleType {
  Int8,
  UInt8,
  Int16,
  UInt16,
  Int32,
  UInt32,
  Int64,
  UInt64,
  Float32,
  Float64
};
enum class ByteOrder { Little, Big };

/// Parses "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64",
/// "uint64", "float32" (or "float"), "float64" (or "double"); `what` names the
/// flag or field in the error.
SampleType parse_sample_type(const std::string& text, const std::string& what);
const char* to_string(SampleType type);

/// What a headerless raw file holds: dims.x * dims.y * dims.z samples, x
/// varying fastest.
struct RawLayout {
  glm::ivec3 dims{0};
  SampleType type = SampleType::UInt8;
  ByteOrder byte_order = ByteOrder::Little;
  glm::dvec3 spacing{1.0};
  glm::dvec3 origin{0.0};
};

/// A raw file whose size must equal the layout's exactly. Types are kept or
/// converted as for NRRD.
Volume read_raw(const std::string& path, const RawLayout& layout, const ReadOptions& options = {});

/// NIfTI-1 or NIfTI-2 (.nii, .nii.gz) through niftilib: uint8, int16, uint16, float32
/// kept, other real types converted to float32; scl_slope/scl_inter applied
/// (then float32); sform (else qform, else pixdim) gives the placement:
/// axis-aligned grids are permuted and flipped into world (RAS) axes, others
/// keep their voxel sizes with a warning.
Volume read_nifti(const std::string& path, const ReadOptions& options = {});

/// MetaImage (.mhd with its data file or slice files, or .mha) through
/// clrender's own strict header parser: raw (binary or ASCII) or zlib/gzip
/// CompressedData; types as for NRRD; ElementSpacing, Offset and an
/// axis-aligned TransformMatrix as for NIfTI.
Volume read_metaimage(const std::string& path, const ReadOptions& options = {});

/// NRRD through teem: attached (.nrrd) and detached (.nhdr) headers, raw and
/// gzip encodings, both endiannesses, `spacings` or axis-aligned
/// `space directions`, `space origin`. uint8, int16, uint16 and float32 are
/// kept as stored; other types (int8, int32, uint32, 64-bit, double) are
/// converted to float32 (exact up to 2^24).
Volume read_nrrd(const std::string& path, const ReadOptions& options = {});

/// A volume's grid without its voxels.
struct VolumeGrid {
  glm::ivec3 dims{0};
  glm::dvec3 spacing{1.0}, origin{0.0};
  VoxelType type = VoxelType::UInt8;
};

/// Box reads, for sort-last rendering where each process holds a part of
/// a volume (Volume::part) and reads only its bytes.
///
/// The grid read_volume(path) gives (dims, spacing and origin in world
/// axes, after any permutation and flip; the stored type), from the header
/// alone, where the file's format lets a box of it be read on its own:
/// NRRD with raw encoding and one data file (attached or detached, any
/// byte or line skip but -1), of a type kept as stored (uint8, int16,
/// uint16, float32); uncompressed NIfTI-1 and NIfTI-2 of those types
/// without scl_slope scaling. std::nullopt for the rest (gzip and other
/// encodings, types converted by teem or niftilib, scaled NIfTI,
/// MetaImage, DICOM): read the whole. Throws InputError for a file
/// read_volume refuses by its header (the data is not read), or whose data
/// is shorter than its header says. Warnings (of the header) go where
/// read_volume's would.
std::optional<VolumeGrid> read_volume_grid(const std::string& path,
                                           const ReadOptions& options = {});

/// The voxels of `box` (indices of read_volume_grid's grid; Volume::part's
/// alignment) of the volume read_volume(path) gives, as a Volume::part: the
/// same geometry, type and voxels, read with one offset read (pread) per
/// contiguous run of the box in the file. Throws InputError (one line
/// naming the file) where read_volume_grid gives std::nullopt, for a box
/// Volume::part refuses, and for faults of the file.
Volume read_volume_part(const std::string& path, VoxelBox box, const ReadOptions& options = {});

/// read_volume_grid and read_volume_part for a headerless raw file, which
/// always allow it (every sample type; converted types per voxel as
/// read_raw does).
VolumeGrid read_raw_grid(const std::string& path, const RawLayout& layout,
                         const ReadOptions& options = {});
Volume read_raw_part(const std::string& path, const RawLayout& layout, VoxelBox box,
                     const ReadOptions& options = {});

/// Transfer function from a JSON file, recognised by content: clrender's own
/// format or a ParaView colour-map preset (one object, or a list of them;
/// `FILE.json#Name` picks one by Name). Both in
/// docs/transfer_function_format.md.
TransferFunction read_transfer_function(const std::string& path);
/// The same from JSON text; `source` names it in error messages,
/// `preset_name` picks a preset from a ParaView list.
TransferFunction parse_transfer_function(const std::string& json_text, const std::string& source,
                                         const std::string& preset_name = "");
/// The transfer function as clrender's JSON (docs/transfer_function_format.md),
/// compact, which parse_transfer_function reads back to an equal one, every
/// number exact: normalised positions, and the domain, or `default_domain`
/// (a volume's value range) where it has none; neither: no domain key.
std::string to_json(const TransferFunction& tf,
                    std::optional<std::pair<double, double>> default_domain = std::nullopt);

/// A built-in preset (ParaView JSON embedded in the library).
struct PresetInfo {
  std::string name;
  std::string description;
};
/// The built-in presets, in a fixed order.
std::vector<PresetInfo> builtin_presets();
/// The built-in preset `name`; InputError listing the names if unknown.
TransferFunction builtin_preset(const std::string& name);

/// Parses "#rrggbb" or "r,g,b" (each in [0, 1]).
glm::dvec3 parse_color(const std::string& text, const std::string& what);

/// Text recorded in an image file, where its format has room for it. PNG and
/// EXR keep both fields; TIFF keeps `description` (its ImageDescription tag);
/// GIF keeps neither. "Software" ("clrender VERSION") is always written.
struct ImageMetadata {
  std::string description;  ///< the "ImageDescription" attribute
  std::string scene;        ///< the "clrender:scene" attribute (the CLI: its scene JSON)
};

/// Writes an image chosen by extension: .png (8-bit sRGB; straight alpha, or
/// composited over `background` when given), .exr, .tif/.tiff (linear
/// premultiplied 32-bit float RGBA). Written to a temporary file beside the
/// target, then renamed, so a failure never leaves a partial file.
void write_image(const std::string& path, const Image& image,
                 const std::optional<glm::dvec4>& background = std::nullopt,
                 const ImageMetadata& metadata = {});

/// The 8-bit sRGB RGBA pixels (row 0 at the top) that write_image puts in a
/// PNG: straight alpha, or composited over `background` when given.
std::vector<std::uint8_t> srgb8_pixels(const Image& image,
                                       const std::optional<glm::dvec4>& background = std::nullopt);

/// The PNG file write_image would write, as bytes in memory (for a server).
/// `compression_level` is zlib's, 0 (none) to 9; -1: OpenImageIO's default.
std::vector<std::uint8_t> encode_png(const Image& image,
                                     const std::optional<glm::dvec4>& background = std::nullopt,
                                     const ImageMetadata& metadata = {},
                                     int compression_level = -1);

/// The metadata of an image file (any format OpenImageIO reads; fields it
/// lacks are empty). Throws InputError when the file cannot be opened.
ImageMetadata read_image_metadata(const std::string& path);

namespace detail {
struct AnimationWriterImpl;
}

/// An animated GIF (looping), written frame by frame to a temporary file and
/// renamed onto `path` by finish(); destroyed unfinished, it leaves nothing.
/// Frames are 8-bit sRGB composited over `background` (default opaque
/// black: GIF has only on/off transparency) and must all have the same size.
class AnimationWriter {
 public:
  /// Whether this build's OpenImageIO writes multi-frame GIFs.
  static bool supported();

  /// Throws InputError when `path` does not end in .gif, its folder is not
  /// writable, `fps` is outside (0, 100] or the GIF writer is missing.
  AnimationWriter(const std::string& path, double fps,
                  const std::optional<glm::dvec4>& background = std::nullopt);
  ~AnimationWriter();
  AnimationWriter(AnimationWriter&&) noexcept;
  AnimationWriter& operator=(AnimationWriter&&) noexcept;

  void add_frame(const Image& image);
  void finish();  ///< closes the file and renames it onto the target

 private:
  std::unique_ptr<detail::AnimationWriterImpl> impl_;
};

/// Throws InputError unless `path` has a supported image extension and its
/// folder exists and is writable; lets the CLI fail before rendering.
void check_image_path(const std::string& path);

}  // namespace clrender
