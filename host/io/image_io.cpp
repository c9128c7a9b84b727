// Image output through OpenImageIO, written atomically.
//
// Every image goes to a temporary file beside the target and is renamed onto
// it only after OIIO has closed it successfully, so neither a failed write nor
// a crash mid-write leaves a truncated image or clobbers a good one.

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <vector>

#include "core/text.hpp"

namespace clrender {
namespace {

namespace fs = std::filesystem;

enum class Format { kPng, kExr, kTiff };

// OpenImageIO's messages end in a line break: one line, no trailing space.
std::string one_line(std::string s) {
  s = detail::one_line(std::move(s));
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

using detail::lower_extension;

Format format_of(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".png") return Format::kPng;
  if (ext == ".exr") return Format::kExr;
  if (ext == ".tif" || ext == ".tiff") return Format::kTiff;
  if (ext.empty()) {
    throw InputError(path +
                     ": unsupported image format (no file extension; use .png, .exr or .tif)");
  }
  throw InputError(path + ": unsupported image format '" + ext + "' (use .png, .exr or .tif)");
}

// The exact piecewise sRGB curves (IEC 61966-2-1), not a 2.2 power law, so
// 8-bit values match what other tools produce for the same linear data.
double linear_to_srgb(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

double srgb_to_linear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// NaN becomes 0 rather than poisoning the 8-bit conversion.
double clamp01(double v) { return v > 0.0 ? (v < 1.0 ? v : 1.0) : 0.0; }

std::uint8_t to_byte(double v) {
  return static_cast<std::uint8_t>(std::lround(clamp01(v) * 255.0));
}

// to_byte(linear_to_srgb(v)) for v in [0, 1], by table: the curve's byte is
// a step function of v, and `threshold[b]` is the smallest double whose byte
// is at least b, found by bisection over the doubles' bit patterns (which
// order positive doubles) on the same two functions. Eight comparisons
// replace a pow() per channel (a 512x512 frame: about 2 ms instead of 15),
// giving the same bytes wherever the curve's floating-point evaluation is
// monotonic (tests/unit/test_image_io.cpp compares the two).
class SrgbBytes {
 public:
  SrgbBytes() {
    const auto byte_of = [](std::uint64_t bits) {
      double v;
      std::memcpy(&v, &bits, sizeof v);
      return to_byte(linear_to_srgb(v));
    };
    std::uint64_t one;
    const double one_d = 1.0;
    std::memcpy(&one, &one_d, sizeof one);
    threshold_[0] = 0.0;
    for (int b = 1; b < 256; ++b) {
      std::uint64_t lo = 0, hi = one;  // byte_of(lo) < b <= byte_of(hi)
      while (hi - lo > 1) {
        const std::uint64_t mid = lo + (hi - lo) / 2;
        (byte_of(mid) >= b ? hi : lo) = mid;
      }
      std::memcpy(&threshold_[b], &hi, sizeof(double));
    }
  }
  std::uint8_t operator()(double v) const {  // v in [0, 1]
    // b + step never passes 255 (128 + 64 + ... + 1); no branches, so
    // noisy images cost no mispredictions.
    int b = 0;
    for (int step = 128; step > 0; step >>= 1) b += step * int(threshold_[b + step] <= v);
    return static_cast<std::uint8_t>(b);
  }

 private:
  double threshold_[256];
};

// Linear premultiplied floats to 8-bit sRGB with straight alpha.
//
// The background is taken as a display colour, the way users pick one
// ("#202020", "1,1,1"): its r, g, b are sRGB-encoded and are decoded to linear
// before compositing, and its alpha is straight (non-premultiplied). The
// composite is the usual "over": C + (1 - A) * bg_a * bg_lin and
// A + (1 - A) * bg_a. With an opaque background (the common case) the result
// is opaque and needs no un-premultiplying.
std::vector<std::uint8_t> to_png_pixels(const Image& image,
                                        const std::optional<glm::dvec4>& background) {
  static const SrgbBytes srgb;
  const std::size_t n = std::size_t(image.width) * image.height;
  std::vector<std::uint8_t> out(n * 4);
  glm::dvec3 bg_lin(0.0);
  double bg_a = 0.0;
  if (background) {
    for (int k = 0; k < 3; ++k) bg_lin[k] = srgb_to_linear((*background)[k]);
    bg_a = (*background)[3];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = &image.rgba[i * 4];
    double a = clamp01(p[3]);
    glm::dvec3 c(p[0], p[1], p[2]);
    if (background) {
      c += (1.0 - a) * bg_a * bg_lin;
      a += (1.0 - a) * bg_a;
    }
    for (int k = 0; k < 3; ++k) {
      // Fully transparent pixels carry no colour; 0 avoids dividing by 0.
      const double straight = a > 0.0 ? c[k] / a : 0.0;
      out[i * 4 + k] = srgb(clamp01(straight));
    }
    out[i * 4 + 3] = to_byte(a);
  }
  return out;
}

// A name unique within this process (counter) and among processes (pid),
// keeping the real extension last so OIIO picks the same format plugin. The
// stem is shortened so a target name near NAME_MAX still gets a legal
// temporary name.
fs::path temporary_path_for(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  std::string stem = target.stem().string();
  constexpr std::size_t kMaxStem = 100;
  if (stem.size() > kMaxStem) {
    std::size_t keep = kMaxStem;
    // Do not cut a UTF-8 sequence in half.
    while (keep > 0 && (static_cast<unsigned char>(stem[keep]) & 0xC0) == 0x80) --keep;
    stem.resize(keep);
  }
  std::ostringstream name;
  name << stem << ".tmp-" << ::getpid() << "-" << counter++ << target.extension().string();
  return target.parent_path() / name.str();
}

void validate(const std::string& path, const Image& image,
              const std::optional<glm::dvec4>& background) {
  if (image.width <= 0 || image.height <= 0) {
    throw InputError(path + ": cannot write an empty image (" + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + ")");
  }
  const std::size_t expected = std::size_t(image.width) * image.height * 4;
  if (image.rgba.size() != expected) {
    throw InputError(path + ": image is " + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + " but holds " +
                     std::to_string(image.rgba.size()) + " floats (expected " +
                     std::to_string(expected) + ")");
  }
  if (!image.value.empty() && image.value.size() != expected / 4) {
    throw InputError(path + ": image holds " + std::to_string(image.value.size()) + " values for " +
                     std::to_string(expected / 4) + " pixels");
  }
  if (!image.depth.empty() && image.depth.size() != expected / 4) {
    throw InputError(path + ": image holds " + std::to_string(image.depth.size()) + " depths for " +
                     std::to_string(expected / 4) + " pixels");
  }
  if (background) {
    for (int k = 0; k < 4; ++k) {
      const double v = (*background)[k];
      if (!(v >= 0.0 && v <= 1.0)) {
        std::ostringstream m;
        m << path << ": background component " << k << " = " << v << " is outside [0, 1]";
        throw InputError(m.str());
      }
    }
  }
}

// The target is not a folder and its folder exists and is writable.
void check_output_folder(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory");
  fs::path folder = fs::path(path).parent_path();
  if (folder.empty()) folder = ".";
  const fs::file_status status = fs::status(folder, ec);
  if (!fs::exists(status)) {
    throw InputError(path + ": folder '" + folder.string() + "' does not exist");
  }
  if (!fs::is_directory(status)) {
    throw InputError(path + ": '" + folder.string() + "' is not a folder");
  }
  // Writing the temporary and renaming it needs write and search permission
  // on the folder; the target file's own permissions do not matter.
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    throw InputError(path + ": folder '" + folder.string() + "' is not writable");
  }
}

// A temporary file beside `target`, removed on every way out but commit(),
// exceptions included.
class TemporaryFile {
 public:
  explicit TemporaryFile(const std::string& target)
      : target_(target), path_(temporary_path_for(target_)) {}
  ~TemporaryFile() {
    std::error_code ignored;
    if (!committed_) fs::remove(path_, ignored);
  }
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;

  std::string path() const { return path_.string(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw InputError(target_.string() + ": cannot write image: " + one_line(why));
  }
  void commit() {
    std::error_code ec;
    fs::rename(path_, target_, ec);
    if (ec) fail("renaming '" + path_.string() + "' onto it failed: " + ec.message());
    committed_ = true;
  }

 private:
  fs::path target_, path_;
  bool committed_ = false;
};

void set_metadata(OIIO::ImageSpec& spec, const ImageMetadata& metadata) {
  spec.attribute("Software", "clrender " CLRENDER_VERSION);
  if (!metadata.description.empty()) spec.attribute("ImageDescription", metadata.description);
  if (!metadata.scene.empty()) spec.attribute("clrender:scene", metadata.scene);
}

}  // namespace

void check_image_path(const std::string& path) {
  if (path.empty()) throw InputError("output image: empty file name");
  format_of(path);
  check_output_folder(path);
}

void write_image(const std::string& path, const Image& image,
                 const std::optional<glm::dvec4>& background, const ImageMetadata& metadata) {
  // All checks come before the first byte is written.
  check_image_path(path);
  const Format format = format_of(path);
  validate(path, image, background);

  OIIO::ImageSpec spec;
  std::vector<std::uint8_t> bytes;
  std::vector<float> interleaved;  // EXR with depth or value channels
  const void* pixels = nullptr;
  if (format == Format::kPng) {
    spec = OIIO::ImageSpec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
    bytes = to_png_pixels(image, background);
    pixels = bytes.data();
    // The bytes are already un-premultiplied; tell OIIO not to do it again.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    spec.attribute("oiio:ColorSpace", "sRGB");
  } else {
    // EXR and TIFF carry the renderer's own data as is: linear, premultiplied,
    // full float (half would round values that tests and tools compare
    // exactly). The background is a display choice and applies to PNG only;
    // these formats keep their alpha for compositing later.
    spec = OIIO::ImageSpec(image.width, image.height, 4, OIIO::TypeDesc::FLOAT);
    pixels = image.rgba.data();
    spec.attribute("oiio:ColorSpace", "Linear");
    if (format == Format::kExr) spec.attribute("compression", "zip");
    // EXR adds the camera-space depth as `Z` (OpenEXR's name for it) and
    // the blend modes' data value as `value`, where the image has them.
    std::vector<std::pair<const char*, const std::vector<float>*>> extra;
    if (!image.depth.empty()) extra.push_back({"Z", &image.depth});
    if (!image.value.empty()) extra.push_back({"value", &image.value});
    if (format == Format::kExr && !extra.empty()) {
      const std::size_t n = std::size_t(image.width) * image.height, c = 4 + extra.size();
      interleaved.resize(n * c);
      for (std::size_t i = 0; i < n; ++i) {
        std::copy_n(&image.rgba[i * 4], 4, &interleaved[i * c]);
        for (std::size_t k = 0; k < extra.size(); ++k) interleaved[i * c + 4 + k] = (*extra[k].second)[i];
      }
      spec = OIIO::ImageSpec(image.width, image.height, int(c), OIIO::TypeDesc::FLOAT);
      spec.channelnames = {"R", "G", "B", "A"};
      for (const auto& e : extra) spec.channelnames.push_back(e.first);
      spec.z_channel = 4;
      if (image.depth.empty()) spec.z_channel = -1;
      spec.attribute("oiio:ColorSpace", "Linear");
      spec.attribute("compression", "zip");
      pixels = interleaved.data();
    }
  }
  spec.alpha_channel = 3;
  set_metadata(spec, metadata);

  TemporaryFile temporary(path);
  {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(temporary.path());
    if (!out) temporary.fail(OIIO::geterror());
    if (!out->open(temporary.path(), spec)) temporary.fail(out->geterror());
    if (!out->write_image(spec.format, pixels)) {
      const std::string why = out->geterror();
      out->close();
      temporary.fail(why);
    }
    if (!out->close()) temporary.fail(out->geterror());
  }
  temporary.commit();
}

std::vector<std::uint8_t> srgb8_pixels(const Image& image,
                                       const std::optional<glm::dvec4>& background) {
  validate("image", image, background);
  return to_png_pixels(image, background);
}

std::vector<std::uint8_t> encode_png(const Image& image,
                                     const std::optional<glm::dvec4>& background,
                                     const ImageMetadata& metadata, int compression_level) {
  validate("PNG in memory", image, background);
  // The same spec as write_image's PNG, so the bytes decode to the same pixels.
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
  const std::vector<std::uint8_t> pixels = to_png_pixels(image, background);
  spec.attribute("oiio:UnassociatedAlpha", 1);
  spec.attribute("oiio:ColorSpace", "sRGB");
  spec.alpha_channel = 3;
  if (compression_level >= 0) spec.attribute("png:compressionLevel", std::min(compression_level, 9));
  set_metadata(spec, metadata);
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  const auto fail = [](const std::string& why) {
    throw Error("PNG in memory: cannot encode: " + one_line(why));
  };
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create("memory.png");
  if (!out) fail(OIIO::geterror());
  if (!out->set_ioproxy(&proxy)) fail("this OpenImageIO's PNG writer takes no I/O proxy");
  if (!out->open("memory.png", spec)) fail(out->geterror());
  if (!out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) || !out->close()) {
    fail(out->geterror());
  }
  return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

ImageMetadata read_image_metadata(const std::string& path) {
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(path + ": cannot read image: " + one_line(OIIO::geterror()));
  const OIIO::ImageSpec& spec = in->spec();
  return {std::string(spec.get_string_attribute("ImageDescription")),
          std::string(spec.get_string_attribute("clrender:scene"))};
}

namespace detail {
struct AnimationWriterImpl {
  AnimationWriterImpl(const std::string& path, double fps, const std::optional<glm::dvec4>& bg)
      : target(path), background(bg.value_or(glm::dvec4(0.0, 0.0, 0.0, 1.0))), temporary(path) {
    // GIF stores the delay in hundredths of a second.
    const int delay = std::max(1, int(std::lround(100.0 / fps)));
    frame_rate[0] = 100;
    frame_rate[1] = delay;
  }
  std::string target;
  glm::dvec4 background;
  TemporaryFile temporary;
  std::unique_ptr<OIIO::ImageOutput> out;
  OIIO::ImageSpec spec;
  int frame_rate[2];
  bool finished = false;
};
}  // namespace detail

bool AnimationWriter::supported() {
  std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create("probe.gif");
  return out && out->supports("appendsubimage");
}

AnimationWriter::AnimationWriter(const std::string& path, double fps,
                                 const std::optional<glm::dvec4>& background) {
  if (lower_extension(path) != ".gif") {
    throw InputError(path + ": an animation is written as .gif");
  }
  if (!(fps > 0.0 && fps <= 100.0)) {
    throw InputError(path + ": frame rate " + std::to_string(fps) + " is outside (0, 100]");
  }
  if (!supported()) {
    throw InputError(path + ": this OpenImageIO cannot write animated GIFs");
  }
  check_output_folder(path);
  validate(path, Image(1, 1), background);
  impl_ = std::make_unique<detail::AnimationWriterImpl>(path, fps, background);
}

AnimationWriter::~AnimationWriter() {
  if (impl_ && impl_->out && !impl_->finished) impl_->out->close();  // the temporary goes
}
AnimationWriter::AnimationWriter(AnimationWriter&&) noexcept = default;
AnimationWriter& AnimationWriter::operator=(AnimationWriter&&) noexcept = default;

void AnimationWriter::add_frame(const Image& image) {
  detail::AnimationWriterImpl& a = *impl_;
  if (a.finished) throw InputError(a.target + ": frame added after finish()");
  validate(a.target, image, std::nullopt);
  const bool first = !a.out;
  if (first) {
    a.out = OIIO::ImageOutput::create(a.temporary.path());
    if (!a.out) a.temporary.fail(OIIO::geterror());
    a.spec = OIIO::ImageSpec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
    a.spec.attribute("FramesPerSecond", OIIO::TypeRational, a.frame_rate);
    a.spec.attribute("oiio:LoopCount", 0);  // forever
    a.spec.attribute("oiio:ColorSpace", "sRGB");
    a.spec.alpha_channel = 3;
  } else if (image.width != a.spec.width || image.height != a.spec.height) {
    throw InputError(a.target + ": frame is " + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + ", the first was " +
                     std::to_string(a.spec.width) + "x" + std::to_string(a.spec.height));
  }
  const std::vector<std::uint8_t> bytes = to_png_pixels(image, a.background);
  if (!a.out->open(a.temporary.path(), a.spec,
                   first ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendSubimage) ||
      !a.out->write_image(OIIO::TypeDesc::UINT8, bytes.data())) {
    a.temporary.fail(a.out->geterror());
  }
}

void AnimationWriter::finish() {
  detail::AnimationWriterImpl& a = *impl_;
  if (!a.out) throw InputError(a.target + ": an animation needs at least one frame");
  if (!a.finished) {
    a.finished = true;
    if (!a.out->close()) a.temporary.fail(a.out->geterror());
    a.temporary.commit();
  }
}

}  // namespace clrender
