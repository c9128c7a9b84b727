#pragma once
/// \file io.hpp
/// Reading volumes and transfer functions, writing images. Every function
/// throws InputError with one line naming the file, the field and the fault.

#include <clrender/image.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <glm/vec4.hpp>
#include <memory>
#include <optional>
#include <string>

namespace clrender {

/// Reads a volume file, choosing the reader by extension (.nrrd, .nhdr).
Volume read_volume(const std::string& path);

/// NRRD through teem: attached (.nrrd) and detached (.nhdr) headers, raw and
/// gzip encodings, both endiannesses, `spacings` or axis-aligned
/// `space directions`, `space origin`. uint8, int16, uint16 and float32 are
/// kept as stored; other types (int8, int32, uint32, 64-bit, double) are
/// converted to float32 (exact up to 2^24).
Volume read_nrrd(const std::string& path);

/// Transfer function from a JSON file (format in README.md).
TransferFunction read_transfer_function(const std::string& path);
/// The same from JSON text; `source` names it in error messages.
TransferFunction parse_transfer_function(const std::string& json_text, const std::string& source);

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
