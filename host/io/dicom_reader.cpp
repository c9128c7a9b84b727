// DICOM series and multi-frame files through GDCM (libgdcm-dev).
//
// GDCM parses the files and decodes the pixel data (raw in any transfer
// syntax, RLE, JPEG baseline/extended/lossless, JPEG-LS, JPEG 2000); the
// geometry is this reader's: slices (or frames) are ordered by
// ImagePositionPatient projected on the slice normal (row x column of
// ImageOrientationPatient), never by file name or InstanceNumber; the
// spacing between slices comes from those positions and must be uniform;
// the grid is placed in patient coordinates (LPS, DICOM's), which are the
// world coordinates, and permuted and flipped into world axes by
// io::place_volume like every other reader's. RescaleSlope/Intercept are
// applied per slice (CT comes out in Hounsfield units).
//
// Two passes: every file's header (up to the pixel data) to gather the
// series and check the geometry, then the chosen series' pixels.
#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmMediaStorage.h>
#include <gdcmPhotometricInterpretation.h>
#include <gdcmPixelFormat.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/geometric.hpp>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <vector>

#include "core/warn.hpp"
#include "io/volume_io.hpp"

namespace clrender {
namespace {

namespace fs = std::filesystem;

// Slice positions may differ from a uniform spacing by this fraction of it
// (rounding in the writer's decimal strings) before the series counts as
// non-uniform; a gap of 1.5 spacings or more is a missing slice.
constexpr double kSpacingTolerance = 1e-3;
// Direction cosines that differ by less than this are the same orientation.
constexpr double kOrientationTolerance = 1e-4;
// At most this many files in a folder are looked at.
constexpr std::size_t kMaxFiles = 100000;

// GDCM keeps global state (its trace streams, codec tables): every use of
// it is serialised here, and its trace output, which goes to std::cerr by
// default, is switched off once (the library never writes to std::cerr).
std::mutex& gdcm_mutex() {
  static std::mutex m;
  return m;
}

void quiet_gdcm() {
  static std::once_flag once;
  std::call_once(once, [] {
    static std::ostringstream sink;
    gdcm::Trace::SetStream(sink);
    gdcm::Trace::DebugOff();
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
  });
}

using Vec = glm::dvec3;

std::string text_of(const gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element) {
  const gdcm::Tag tag(group, element);
  if (!ds.FindDataElement(tag)) return "";
  const gdcm::DataElement& de = ds.GetDataElement(tag);
  const gdcm::ByteValue* bv = de.GetByteValue();
  if (!bv || bv->GetLength() == 0 || !bv->GetPointer()) return "";
  std::string s(bv->GetPointer(), bv->GetLength());
  // Values are padded with spaces (text) or a NUL (UIDs).
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  while (!s.empty() && s.front() == ' ') s.erase(0, 1);
  return s;
}

// A decimal-string (DS/IS) value of exactly `count` numbers, or nothing.
std::optional<std::vector<double>> numbers_of(const gdcm::DataSet& ds, std::uint16_t group,
                                              std::uint16_t element, std::size_t count) {
  const std::string s = text_of(ds, group, element);
  if (s.empty()) return std::nullopt;
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    std::size_t end = s.find('\\', start);
    if (end == std::string::npos) end = s.size();
    const std::string word = io::trim(s.substr(start, end - start));
    char* stop = nullptr;
    const double v = std::strtod(word.c_str(), &stop);
    if (word.empty() || *stop != '\0' || !std::isfinite(v)) return std::nullopt;
    out.push_back(v);
    start = end + 1;
  }
  if (out.size() != count) return std::nullopt;
  return out;
}

// The first item's nested data set of sequence (group, element) in `ds`.
const gdcm::DataSet* first_item(const gdcm::DataSet& ds, std::uint16_t group,
                                std::uint16_t element) {
  const gdcm::Tag tag(group, element);
  if (!ds.FindDataElement(tag)) return nullptr;
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(tag).GetValueAsSQ();
  if (!sq || sq->GetNumberOfItems() < 1) return nullptr;
  return &sq->GetItem(1).GetNestedDataSet();  // GDCM numbers items from 1
}

// An attribute of a functional group (enhanced multi-frame): in the frame's
// own item, else in the shared one.
std::optional<std::vector<double>> group_numbers(const gdcm::DataSet* frame,
                                                 const gdcm::DataSet* shared,
                                                 std::uint16_t sq_group, std::uint16_t sq_element,
                                                 std::uint16_t group, std::uint16_t element,
                                                 std::size_t count) {
  for (const gdcm::DataSet* where : {frame, shared}) {
    if (!where) continue;
    if (const gdcm::DataSet* item = first_item(*where, sq_group, sq_element)) {
      if (auto v = numbers_of(*item, group, element, count)) return v;
    }
  }
  return std::nullopt;
}

// The pixel attributes, read by this reader (GDCM's PixelFormat asserts on
// values it does not expect, such as 2 samples per pixel).
struct Format {
  unsigned samples = 1, bits = 0, stored = 0, high_bit = 0, representation = 0;
  unsigned GetSamplesPerPixel() const { return samples; }
  unsigned GetBitsAllocated() const { return bits; }
  unsigned GetBitsStored() const { return stored; }
  unsigned GetPixelRepresentation() const { return representation; }
  std::string name() const { return (representation ? "int" : "uint") + std::to_string(bits); }
};

// A US value (Rows, BitsAllocated, ...): two bytes, little endian (GDCM's
// reader swaps them from a big-endian file).
std::optional<unsigned> us_of(const gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element) {
  const gdcm::Tag tag(group, element);
  if (!ds.FindDataElement(tag)) return std::nullopt;
  const gdcm::ByteValue* bv = ds.GetDataElement(tag).GetByteValue();
  if (!bv || bv->GetLength() != 2 || !bv->GetPointer()) return std::nullopt;
  const auto* b = reinterpret_cast<const unsigned char*>(bv->GetPointer());
  return unsigned(b[1] << 8 | b[0]);
}

// One slice of the volume: a single-frame file, or one frame of a
// multi-frame file.
struct Slice {
  std::string file;
  int frame = 0;
  std::optional<Vec> position;
  double slope = 1.0, intercept = 0.0;
};

// What the header of one file says.
struct FileInfo {
  std::string file;
  std::string series_uid, modality, description;
  bool image = false;     // has rows, columns and an image SOP class
  std::string not_image;  // why not, for the warning
  unsigned rows = 0, columns = 0, frames = 1;
  Format format;
  io::DicomLayout layout;
  std::string photometric;
  bool big_endian = false;  // the retired explicit VR big endian syntax
  std::optional<std::array<double, 6>> orientation;
  std::optional<std::array<double, 2>> pixel_spacing;  // between rows, between columns
  std::optional<double> slice_spacing;                 // SpacingBetweenSlices / SliceThickness
  std::vector<Slice> slices;                           // one, or one per frame
};

std::string transfer_syntax_name(const gdcm::File& file) {
  const gdcm::TransferSyntax& ts = file.GetHeader().GetDataSetTransferSyntax();
  const char* s = gdcm::TransferSyntax::GetTSString(ts);
  return s ? s : "unknown transfer syntax";
}

// Pass 1 for one file: its header, up to the pixel data. Returns nothing
// when GDCM cannot parse it as DICOM.
std::optional<FileInfo> read_header_unguarded(const std::string& file,
                                              const io::DicomLayout& layout) {
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  if (!reader.ReadUpToTag(gdcm::Tag(0x7fe0, 0x0010))) return std::nullopt;
  const gdcm::File& f = reader.GetFile();
  const gdcm::DataSet& ds = f.GetDataSet();
  FileInfo info;
  info.file = file;
  info.series_uid = text_of(ds, 0x0020, 0x000e);
  info.modality = text_of(ds, 0x0008, 0x0060);
  info.description = text_of(ds, 0x0008, 0x103e);
  gdcm::MediaStorage ms;
  ms.SetFromFile(f);
  info.layout = layout;
  info.columns = us_of(ds, 0x0028, 0x0011).value_or(0);
  info.rows = us_of(ds, 0x0028, 0x0010).value_or(0);
  const std::string sop_class = text_of(ds, 0x0008, 0x0016);
  if (!layout.has_pixels || info.rows == 0 || info.columns == 0) {
    info.not_image = "no image (no Rows, Columns and Pixel Data" +
                     std::string(sop_class.empty() ? ")" : "; SOP class " + sop_class + ")");
    return info;
  }
  if (ms != gdcm::MediaStorage::MS_END && !gdcm::MediaStorage::IsImage(ms)) {
    info.not_image = "no image (SOP class " + sop_class + ")";
    return info;
  }
  info.image = true;
  info.format.samples = us_of(ds, 0x0028, 0x0002).value_or(1);
  info.format.bits = us_of(ds, 0x0028, 0x0100).value_or(0);
  info.format.stored = us_of(ds, 0x0028, 0x0101).value_or(info.format.bits);
  info.format.high_bit = us_of(ds, 0x0028, 0x0102).value_or(info.format.stored - 1);
  info.format.representation = us_of(ds, 0x0028, 0x0103).value_or(0);
  info.photometric = text_of(ds, 0x0028, 0x0004);
  info.big_endian = layout.big_endian;
  if (!text_of(ds, 0x0028, 0x0008).empty()) {
    const auto n = numbers_of(ds, 0x0028, 0x0008, 1);
    if (!n || !((*n)[0] >= 1.0 && (*n)[0] <= 65535.0) || (*n)[0] != std::floor((*n)[0])) {
      io::fail(file, "NumberOfFrames '" + text_of(ds, 0x0028, 0x0008) + "' is not 1 to 65535");
    }
    info.frames = unsigned((*n)[0]);
  }
  const gdcm::DataSet* shared = first_item(ds, 0x5200, 0x9229);
  const gdcm::Tag per_frame_tag(0x5200, 0x9230);
  gdcm::SmartPointer<gdcm::SequenceOfItems> per_frame;
  if (ds.FindDataElement(per_frame_tag)) {
    per_frame = ds.GetDataElement(per_frame_tag).GetValueAsSQ();
  }
  const gdcm::DataSet* frame0 = per_frame && per_frame->GetNumberOfItems() >= 1
                                    ? &per_frame->GetItem(1).GetNestedDataSet()
                                    : nullptr;
  const auto plain_or_group = [&](const gdcm::DataSet* frame, std::uint16_t sq_group,
                                  std::uint16_t sq_element, std::uint16_t group,
                                  std::uint16_t element, std::size_t count) {
    if (auto v = numbers_of(ds, group, element, count)) return v;
    return group_numbers(frame, shared, sq_group, sq_element, group, element, count);
  };
  if (auto o = plain_or_group(frame0, 0x0020, 0x9116, 0x0020, 0x0037, 6)) {
    std::array<double, 6> a;
    std::copy(o->begin(), o->end(), a.begin());
    info.orientation = a;
  }
  if (auto s = plain_or_group(frame0, 0x0028, 0x9110, 0x0028, 0x0030, 2)) {
    info.pixel_spacing = std::array<double, 2>{(*s)[0], (*s)[1]};
  }
  if (auto s = plain_or_group(frame0, 0x0028, 0x9110, 0x0018, 0x0088, 1)) {
    info.slice_spacing = (*s)[0];
  } else if (auto t = plain_or_group(frame0, 0x0028, 0x9110, 0x0018, 0x0050, 1)) {
    info.slice_spacing = (*t)[0];
  }
  const auto slice_of = [&](const gdcm::DataSet* frame, int index) {
    Slice s;
    s.file = file;
    s.frame = index;
    if (auto p = plain_or_group(frame, 0x0020, 0x9113, 0x0020, 0x0032, 3)) {
      s.position = Vec((*p)[0], (*p)[1], (*p)[2]);
    }
    auto slope = plain_or_group(frame, 0x0028, 0x9145, 0x0028, 0x1053, 1);
    auto intercept = plain_or_group(frame, 0x0028, 0x9145, 0x0028, 0x1052, 1);
    // RT dose: DoseGridScaling turns stored values into Gy.
    if (!slope && ms == gdcm::MediaStorage::RTDoseStorage) {
      slope = numbers_of(ds, 0x3004, 0x000e, 1);
    }
    if (slope && (*slope)[0] != 0.0) s.slope = (*slope)[0];
    if (intercept) s.intercept = (*intercept)[0];
    return s;
  };
  if (info.frames == 1) {
    info.slices.push_back(slice_of(frame0, 0));
    return info;
  }
  if (per_frame && per_frame->GetNumberOfItems() == info.frames) {
    for (unsigned k = 0; k < info.frames; ++k) {
      // The frame's own position first: the top level holds none in an
      // enhanced file, or the first frame's.
      const gdcm::DataSet* frame = &per_frame->GetItem(k + 1).GetNestedDataSet();
      Slice s = slice_of(frame, int(k));
      if (auto p = group_numbers(frame, nullptr, 0x0020, 0x9113, 0x0020, 0x0032, 3)) {
        s.position = Vec((*p)[0], (*p)[1], (*p)[2]);
      }
      info.slices.push_back(s);
    }
    return info;
  }
  // Legacy multi-frame: the first frame's position, and the frames' offsets
  // along the normal from GridFrameOffsetVector (RT dose) or the spacing.
  const Slice first = slice_of(nullptr, 0);
  const auto offsets = numbers_of(ds, 0x3004, 0x000c, info.frames);
  for (unsigned k = 0; k < info.frames; ++k) {
    Slice s = first;
    s.frame = int(k);
    s.position.reset();
    if (first.position && info.orientation) {
      const auto& o = *info.orientation;
      const Vec n = glm::cross(Vec(o[0], o[1], o[2]), Vec(o[3], o[4], o[5]));
      double along = 0.0;
      if (offsets) {
        along = (*offsets)[k];
      } else if (info.slice_spacing) {
        along = k * *info.slice_spacing;
      } else {
        break;  // no position for the frames: refused below
      }
      s.position = *first.position + along * n;
    }
    info.slices.push_back(s);
  }
  return info;
}

// GDCM reports most faults by return value, some by throwing (its own
// exceptions, std::bad_alloc for a length field it believes): either way
// the file is not one clrender can read.
//
// GDCM sees only files whose structure clrender has walked first
// (io::check_dicom_structure): a file without the Part 10 "DICM" prefix is
// not DICOM (nothing); a malformed one is an error naming it.
std::optional<FileInfo> read_header(const std::string& file) {
  std::error_code ec;
  const std::uint64_t size = fs::file_size(file, ec);
  if (ec || !io::looks_like_dicom(file)) return std::nullopt;
  const io::DicomLayout layout = io::check_dicom_structure(file, size);
  try {
    return read_header_unguarded(file, layout);
  } catch (const Error&) {
    throw;
  } catch (const std::exception&) {
    return std::nullopt;
  } catch (...) {  // GDCM throws a std::string where an assertion is compiled out
    return std::nullopt;
  }
}

std::string describe_series(const std::vector<const FileInfo*>& files, std::size_t slices) {
  const FileInfo& f = *files.front();
  std::ostringstream m;
  m << f.series_uid << " (" << (f.modality.empty() ? "?" : f.modality) << ", '" << f.description
    << "', " << slices << (slices == 1 ? " slice)" : " slices)");
  return m.str();
}

// The samples of one frame, as GDCM decodes them, turned to doubles with the
// bits above BitsStored dropped (they may hold overlays) and sign extended.
void frame_values(const std::string& file, const std::vector<char>& buffer, std::size_t frame,
                  std::size_t count, const Format& pf, std::vector<double>& out) {
  const unsigned bits = pf.GetBitsAllocated();
  const unsigned stored = pf.GetBitsStored();
  const bool is_signed = pf.GetPixelRepresentation() == 1;
  const std::size_t es = bits / 8;
  if (buffer.size() < (frame + 1) * count * es) io::fail(file, "pixel data shorter than the image");
  const char* p = buffer.data() + frame * count * es;
  out.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::uint64_t u = 0;
    if (es == 1) {
      u = std::uint8_t(p[i]);
    } else if (es == 2) {
      std::uint16_t v;
      std::memcpy(&v, p + 2 * i, 2);
      u = v;
    } else {
      std::uint32_t v;
      std::memcpy(&v, p + 4 * i, 4);
      u = v;
    }
    if (stored < 64) u &= (std::uint64_t(1) << stored) - 1;
    double v = double(u);
    if (is_signed && stored > 0 && (u >> (stored - 1)) & 1u) v -= std::ldexp(1.0, int(stored));
    out[i] = v;
  }
}

// RLE Lossless (DICOM PS3.5 annex G), decoded here: GDCM 3.0's RLE codec
// reads past its buffers on corrupt segments (a SEGV found by fuzz_dicom).
// One fragment per frame; each holds a 64-byte header (the number of
// segments, one per byte of a sample, and their offsets) and PackBits
// segments, the most significant byte's first.
void decode_rle_frame(const std::string& file, const char* in, std::size_t size, std::size_t pixels,
                      unsigned bytes, char* out) {
  const auto u32 = [&](std::size_t at) {
    const auto* b = reinterpret_cast<const unsigned char*>(in + at);
    return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 |
           std::uint32_t(b[3]) << 24;
  };
  if (size < 64 || u32(0) != bytes) {
    io::fail(file, "RLE fragment without a header of " + std::to_string(bytes) + " segments");
  }
  for (unsigned s = 0; s < bytes; ++s) {
    const std::size_t begin = u32(4 + 4 * s);
    const std::size_t end = s + 1 < bytes ? u32(8 + 4 * s) : size;
    if (begin < 64 || begin > end || end > size) io::fail(file, "RLE segment offsets out of order");
    std::size_t at = begin, done = 0;
    const std::size_t shift = bytes - 1 - s;  // little-endian samples
    while (done < pixels) {
      if (at >= end) io::fail(file, "RLE segment ends early");
      const int n = static_cast<signed char>(in[at++]);
      if (n >= 0) {
        if (at + std::size_t(n) + 1 > end || done + std::size_t(n) + 1 > pixels) {
          io::fail(file, "RLE literal run past its segment or frame");
        }
        for (int r = 0; r <= n; ++r) out[(done++) * bytes + shift] = in[at++];
      } else if (n != -128) {
        if (at >= end || done + std::size_t(1 - n) > pixels) {
          io::fail(file, "RLE replicate run past its segment or frame");
        }
        const char v = in[at++];
        for (int r = 0; r < 1 - n; ++r) out[(done++) * bytes + shift] = v;
      }
    }
  }
}

void decode_rle(const std::string& file, std::size_t pixels, unsigned frames, unsigned bytes,
                std::vector<char>& buffer) {
  gdcm::Reader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) io::fail(file, "cannot read the image (RLE Lossless)");
  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  const gdcm::SequenceOfFragments* fragments =
      ds.GetDataElement(gdcm::Tag(0x7fe0, 0x0010)).GetSequenceOfFragments();
  if (!fragments || fragments->GetNumberOfFragments() != frames) {
    io::fail(file, "RLE pixel data in " +
                       std::to_string(fragments ? fragments->GetNumberOfFragments() : 0) +
                       " fragments for " + std::to_string(frames) + " frames (need one each)");
  }
  buffer.assign(pixels * frames * bytes, 0);
  for (unsigned f = 0; f < frames; ++f) {
    const gdcm::ByteValue* bv = fragments->GetFragment(f).GetByteValue();
    if (!bv || !bv->GetPointer()) io::fail(file, "an empty RLE fragment");
    decode_rle_frame(file, bv->GetPointer(), bv->GetLength(), pixels, bytes,
                     buffer.data() + std::size_t(f) * pixels * bytes);
  }
}

// Pass 2 for one file: its frames' samples, decoded, into `buffer`
// (little endian, `bits` per sample).
//
// GDCM's ImageReader is not used: its PixmapReader reads some forty
// attributes of its own (the pixel module, palettes, overlays, curves, the
// icon, rescale, spacing) and asserts on values it does not expect (an
// attribute of another VR, a palette without its tables: aborts found by
// fuzz_dicom). The image handed to GDCM's codecs is built here from the
// attributes this reader has read and checked: the size, the pixel format,
// the photometric interpretation, the transfer syntax and the pixel data
// element, nothing else.
void load_pixels(const FileInfo& info, std::size_t pixels, unsigned frames, unsigned bits,
                 std::vector<char>& buffer) {
  const std::string& file = info.file;
  if (info.layout.rle) {
    decode_rle(file, pixels, frames, bits / 8, buffer);
    return;
  }
  try {
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    if (!reader.Read()) {
      io::fail(file, "cannot read the image (" + transfer_syntax_name(reader.GetFile()) + ")");
    }
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    const gdcm::Tag pixel_tag(0x7fe0, 0x0010);
    if (!ds.FindDataElement(pixel_tag)) io::fail(file, "no pixel data");
    gdcm::Image image;
    image.SetNumberOfDimensions(frames > 1 ? 3 : 2);
    image.SetDimension(0, info.columns);
    image.SetDimension(1, info.rows);
    if (frames > 1) image.SetDimension(2, frames);
    gdcm::PixelFormat pf;
    pf.SetSamplesPerPixel(1);
    pf.SetBitsAllocated(std::uint16_t(info.format.bits));
    pf.SetBitsStored(std::uint16_t(info.format.stored));
    pf.SetHighBit(std::uint16_t(info.format.high_bit));
    pf.SetPixelRepresentation(std::uint16_t(info.format.representation));
    image.SetPixelFormat(pf);
    image.SetPhotometricInterpretation(info.photometric == "MONOCHROME1"
                                           ? gdcm::PhotometricInterpretation::MONOCHROME1
                                           : gdcm::PhotometricInterpretation::MONOCHROME2);
    image.SetTransferSyntax(reader.GetFile().GetHeader().GetDataSetTransferSyntax());
    image.SetNeedByteSwap(false);
    image.SetDataElement(ds.GetDataElement(pixel_tag));
    const std::size_t need = pixels * frames * (bits / 8);
    if (image.GetBufferLength() != need) {
      io::fail(file, "pixel data of " + std::to_string(image.GetBufferLength()) +
                         " bytes where the header needs " + std::to_string(need));
    }
    buffer.assign(need, 0);
    if (!image.GetBuffer(buffer.data())) {
      io::fail(file,
               "cannot decode the pixel data (" + transfer_syntax_name(reader.GetFile()) + ")");
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    io::fail(file, std::string("cannot read the image: GDCM fails (") + e.what() + ")");
  } catch (...) {
    io::fail(file, "cannot read the image: GDCM fails");
  }
}

// read_dicom's steps, in the order it takes them.

// The given file's header (when `path` is a file): it must be a DICOM image.
std::optional<FileInfo> given_file(const std::string& path, bool is_dir) {
  if (is_dir) return std::nullopt;
  std::optional<FileInfo> given = read_header(path);
  if (!given) io::fail(path, "not a DICOM file (no \"DICM\" after a 128-byte preamble)");
  if (!given->image) io::fail(path, "DICOM object with " + given->not_image);
  return given;
}

// The files to look at: the folder's, or the given file and the other files
// of its folder (for its series; a multi-frame file alone), in name order
// for stable messages.
std::vector<std::string> gather_files(const std::string& path, bool is_dir,
                                      const std::optional<FileInfo>& given) {
  if (!is_dir && given->frames != 1) return {path};
  const fs::path folder = is_dir ? fs::path(path) : fs::path(path).parent_path();
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder.empty() ? fs::path(".") : folder, ec)) {
    std::error_code fec;
    if (!e.is_regular_file(fec) || fs::file_size(e.path(), fec) == 0) continue;
    const std::string name = e.path().filename().string();
    if (io::lower(name) == "dicomdir") continue;
    names.push_back(e.path().string());
    if (names.size() > kMaxFiles) io::fail(path, "more than 100000 files");
  }
  if (ec) io::fail(path, "cannot read the folder: " + ec.message());
  std::sort(names.begin(), names.end());
  return names;
}

// Pass 1: the headers of the DICOM files among `names` (the given file's is
// read already), with a warning naming the others.
std::vector<FileInfo> read_headers(const std::vector<std::string>& names, const std::string& path,
                                   const std::optional<FileInfo>& given, Log* log) {
  std::vector<FileInfo> infos;
  std::vector<std::string> not_dicom;
  for (const std::string& name : names) {
    if (given && name == path) {
      infos.push_back(*given);
      continue;
    }
    std::optional<FileInfo> info = read_header(name);
    if (!info) {
      not_dicom.push_back(name);
      continue;
    }
    infos.push_back(std::move(*info));
  }
  if (!not_dicom.empty()) {
    detail::warn(log, path,
                 std::to_string(not_dicom.size()) + " file" + (not_dicom.size() > 1 ? "s" : "") +
                     " skipped, not DICOM: " + fs::path(not_dicom[0]).filename().string() +
                     (not_dicom.size() > 1 ? ", ..." : ""));
  }
  return infos;
}

// The image files of one series by SeriesInstanceUID: the one asked for
// (`wanted`, or the given file's), else the only one; with a warning naming
// the series' objects that are no image.
std::vector<const FileInfo*> choose_series(const std::vector<FileInfo>& infos,
                                           const std::string& path, bool is_dir,
                                           const std::optional<FileInfo>& given,
                                           std::string wanted, Log* log) {
  std::map<std::string, std::vector<const FileInfo*>> series;
  std::vector<const FileInfo*> others;
  for (const FileInfo& f : infos) (f.image ? series[f.series_uid] : others).push_back(&f);
  if (series.empty()) {
    if (!others.empty())
      io::fail(others[0]->file, "DICOM object with " + others[0]->not_image +
                                    (others.size() > 1 ? "; and no image in the folder" : ""));
    io::fail(path, is_dir ? "no DICOM files in the folder" : "not a DICOM file");
  }
  if (given) {
    if (!wanted.empty() && wanted != given->series_uid) {
      io::fail(path,
               "is in series " + given->series_uid + ", not the series asked for (" + wanted + ")");
    }
    wanted = given->series_uid;
  }
  const auto count_slices = [](const std::vector<const FileInfo*>& files) {
    std::size_t n = 0;
    for (const FileInfo* f : files) n += f->slices.size();
    return n;
  };
  const auto list = [&] {
    std::string text;
    for (const auto& [uid, files] : series) {
      text += (text.empty() ? "" : "; ") + describe_series(files, count_slices(files));
    }
    return text;
  };
  if (wanted.empty() && series.size() > 1) {
    io::fail(path, std::to_string(series.size()) + " series; pick one (--series UID): " + list());
  }
  const auto chosen = wanted.empty() ? series.begin() : series.find(wanted);
  if (chosen == series.end()) {
    io::fail(path, "no series " + wanted + " (there " +
                       (series.size() == 1 ? std::string("is ") : std::string("are ")) + list() +
                       ")");
  }
  std::vector<const FileInfo*> skipped;
  for (const FileInfo* o : others) {
    if (o->series_uid == chosen->first || o->series_uid.empty()) skipped.push_back(o);
  }
  if (!skipped.empty()) {
    detail::warn(
        log, path,
        std::to_string(skipped.size()) + " DICOM object" + (skipped.size() > 1 ? "s" : "") +
            " without an image skipped: " + fs::path(skipped[0]->file).filename().string() + ", " +
            skipped[0]->not_image + (skipped.size() > 1 ? ", ..." : ""));
  }
  return chosen->second;
}

// The series' pixel format, the first file's, which the reader must
// support: one greyscale sample of 8, 16 or 32 bits, in one file when it
// has several frames.
void check_pixel_format(const std::vector<const FileInfo*>& files, const std::string& path) {
  const FileInfo& ref = *files.front();
  const std::size_t multi = std::size_t(
      std::count_if(files.begin(), files.end(), [](const FileInfo* f) { return f->frames > 1; }));
  if (multi > 0 && files.size() > 1) {
    io::fail(path, "series " + ref.series_uid + " mixes " + std::to_string(multi) +
                       " multi-frame file" + (multi > 1 ? "s" : "") +
                       " with other files; give one file");
  }
  const Format& pf = ref.format;
  if (pf.GetSamplesPerPixel() != 1) {
    io::fail(ref.file, "has " + std::to_string(pf.GetSamplesPerPixel()) + " samples per pixel (" +
                           ref.photometric + "); only greyscale images are supported");
  }
  if (ref.photometric == "PALETTE COLOR") {
    io::fail(ref.file, "is a PALETTE COLOR image; only greyscale images are supported");
  }
  const unsigned bits = pf.GetBitsAllocated();
  if (bits != 8 && bits != 16 && bits != 32) {
    io::fail(ref.file,
             std::to_string(bits) + " bits allocated per sample (8, 16 or 32 are supported)");
  }
  if (pf.GetBitsStored() == 0 || pf.GetBitsStored() > bits) {
    io::fail(ref.file, "BitsStored " + std::to_string(pf.GetBitsStored()) + " of " +
                           std::to_string(bits) + " bits allocated");
  }
  // GDCM 3.0 swaps the 16-bit halves of 32-bit big-endian samples, not
  // their bytes (rtdose_expb.dcm of pydicom's test files reads wrong).
  if (bits == 32 &&
      std::any_of(files.begin(), files.end(), [](const FileInfo* f) { return f->big_endian; })) {
    io::fail(ref.file,
             "32-bit samples in the explicit VR big endian transfer syntax are not "
             "supported (GDCM decodes them wrongly); convert the file to little endian");
  }
  if (pf.high_bit != pf.stored - 1 || pf.representation > 1) {
    io::fail(ref.file, "HighBit " + std::to_string(pf.high_bit) + " with BitsStored " +
                           std::to_string(pf.stored) + ", PixelRepresentation " +
                           std::to_string(pf.representation) +
                           " (need HighBit = BitsStored - 1, PixelRepresentation 0 or 1)");
  }
  if (!ref.photometric.empty() && ref.photometric != "MONOCHROME1" &&
      ref.photometric != "MONOCHROME2") {
    io::fail(ref.file, "PhotometricInterpretation " + ref.photometric +
                           " (only greyscale, MONOCHROME1 or MONOCHROME2, is supported)");
  }
}

// The directions of a slice's rows and columns and its normal, in patient
// coordinates.
struct SliceAxes {
  Vec row, col, normal;
};

// The first file's orientation and pixel spacing, which must be there and
// make sense.
SliceAxes slice_axes(const FileInfo& ref) {
  if (!ref.orientation) io::fail(ref.file, "no ImageOrientationPatient: cannot place the slices");
  if (!ref.pixel_spacing) {
    io::fail(ref.file, "no PixelSpacing: the in-plane voxel size is unknown");
  }
  const auto& o = *ref.orientation;
  const Vec row(o[0], o[1], o[2]), col(o[3], o[4], o[5]);
  if (std::fabs(glm::length(row) - 1.0) > 1e-3 || std::fabs(glm::length(col) - 1.0) > 1e-3 ||
      std::fabs(glm::dot(row, col)) > 1e-3) {
    io::fail(ref.file, "ImageOrientationPatient is not two orthogonal unit vectors");
  }
  const Vec normal = glm::normalize(glm::cross(row, col));
  for (const auto& s : *ref.pixel_spacing) {
    if (!(s > 0.0)) io::fail(ref.file, "PixelSpacing is not positive");
  }
  return {row, col, normal};
}

// Every file of the series has the first one's size, pixel format,
// photometric interpretation, orientation and pixel spacing.
void check_files_agree(const std::vector<const FileInfo*>& files) {
  const FileInfo& ref = *files.front();
  const Format& pf = ref.format;
  const auto& o = *ref.orientation;
  for (const FileInfo* f : files) {
    const auto& fp = f->format;
    if (f->rows != ref.rows || f->columns != ref.columns) {
      io::fail(f->file, std::to_string(f->columns) + "x" + std::to_string(f->rows) +
                            " pixels where " + fs::path(ref.file).filename().string() + " has " +
                            std::to_string(ref.columns) + "x" + std::to_string(ref.rows) +
                            " (mixed sizes in series " + ref.series_uid + ")");
    }
    if (fp.GetBitsAllocated() != pf.GetBitsAllocated() ||
        fp.GetPixelRepresentation() != pf.GetPixelRepresentation() ||
        fp.GetSamplesPerPixel() != 1 || fp.stored != pf.stored || fp.high_bit != pf.high_bit) {
      io::fail(f->file, "pixel format differs from " + fs::path(ref.file).filename().string() +
                            "'s (mixed pixel formats in series " + ref.series_uid + ")");
    }
    if (!f->photometric.empty() && f->photometric != "MONOCHROME1" &&
        f->photometric != "MONOCHROME2") {
      io::fail(f->file, "PhotometricInterpretation " + f->photometric +
                            " (only greyscale, MONOCHROME1 or MONOCHROME2, is supported)");
    }
    if (f->photometric != ref.photometric) {
      io::fail(f->file, "PhotometricInterpretation " +
                            (f->photometric.empty() ? std::string("(none)") : f->photometric) +
                            " where " + fs::path(ref.file).filename().string() + " has " +
                            (ref.photometric.empty() ? std::string("none") : ref.photometric) +
                            " (mixed photometric interpretations in series " + ref.series_uid +
                            ")");
    }
    if (!f->orientation) io::fail(f->file, "no ImageOrientationPatient: cannot place the slice");
    for (int c = 0; c < 6; ++c) {
      if (std::fabs((*f->orientation)[std::size_t(c)] - o[std::size_t(c)]) >
          kOrientationTolerance) {
        io::fail(f->file, "ImageOrientationPatient differs from " +
                              fs::path(ref.file).filename().string() +
                              "'s (mixed orientations in series " + ref.series_uid + ")");
      }
    }
    if (!f->pixel_spacing ||
        std::fabs((*f->pixel_spacing)[0] - (*ref.pixel_spacing)[0]) >
            1e-4 * (*ref.pixel_spacing)[0] ||
        std::fabs((*f->pixel_spacing)[1] - (*ref.pixel_spacing)[1]) >
            1e-4 * (*ref.pixel_spacing)[1]) {
      io::fail(f->file, "PixelSpacing differs from " + fs::path(ref.file).filename().string() +
                            "'s (mixed pixel sizes in series " + ref.series_uid + ")");
    }
  }
}

// What a slice is called in messages: "frame" of a multi-frame file, else
// "slice"; and one slice's name, its frame number or file name.
std::string slice_unit(const FileInfo& ref) { return ref.frames > 1 ? "frame" : "slice"; }
std::string slice_name(const FileInfo& ref, const Slice& s) {
  return ref.frames > 1 ? "frame " + std::to_string(s.frame + 1)
                        : fs::path(s.file).filename().string();
}

// The series' slices (or frames), each with a position, two or more.
std::vector<Slice> series_slices(const std::vector<const FileInfo*>& files,
                                 const std::string& path, bool is_dir) {
  const FileInfo& ref = *files.front();
  std::vector<Slice> slices;
  for (const FileInfo* f : files) {
    if (f->frames > 1 && f->slices.size() != f->frames) {
      io::fail(f->file,
               "multi-frame image without a position per frame (no per-frame "
               "functional groups, GridFrameOffsetVector or SpacingBetweenSlices)");
    }
    for (const Slice& s : f->slices) {
      if (!s.position) {
        io::fail(f->file, std::string("no ImagePositionPatient") +
                              (f->frames > 1 ? " for frame " + std::to_string(s.frame + 1) : "") +
                              ": cannot order the slices");
      }
      slices.push_back(s);
    }
  }
  if (slices.size() < 2) {
    io::fail(is_dir ? path : slices[0].file, "series " + ref.series_uid + " has one " +
                                                 slice_unit(ref) +
                                                 " (a 2-D image; a volume needs two or more)");
  }
  return slices;
}

// The slices in position order along the normal, uniformly spaced: no two
// at one position, none missing. `where` names the series in messages.
void sort_slices(std::vector<Slice>& slices, const FileInfo& ref, const Vec& normal,
                 const std::string& where) {
  std::stable_sort(slices.begin(), slices.end(), [&](const Slice& a, const Slice& b) {
    return glm::dot(*a.position, normal) < glm::dot(*b.position, normal);
  });
  std::vector<double> gaps;
  for (std::size_t k = 1; k < slices.size(); ++k) {
    gaps.push_back(glm::dot(*slices[k].position - *slices[k - 1].position, normal));
  }
  std::vector<double> sorted_gaps = gaps;
  std::sort(sorted_gaps.begin(), sorted_gaps.end());
  const double typical = sorted_gaps[sorted_gaps.size() / 2];
  const std::string unit = slice_unit(ref);
  for (std::size_t k = 0; k < gaps.size(); ++k) {
    const double g = gaps[k];
    const std::string pair = slice_name(ref, slices[k]) + " and " + slice_name(ref, slices[k + 1]);
    if (g < 1e-4 * std::max(1.0, typical)) {
      io::fail(where, "two " + unit + "s at the same position: " + pair +
                          " (several acquisitions, echoes or time points in one series)");
    }
    std::ostringstream m;
    m.precision(6);
    if (g > 1.5 * typical) {
      m << "a " << unit << " is missing between " << pair << ": they are " << g
        << " apart where the spacing is " << typical;
      io::fail(where, m.str());
    }
    if (std::fabs(g - typical) > kSpacingTolerance * typical) {
      m << unit << " spacing is not uniform: " << pair << " are " << g
        << " apart where the others are " << typical << " (resample the series first)";
      io::fail(where, m.str());
    }
  }
}

// The distance between sorted slices along the normal; the stack must run
// along it (no gantry tilt).
double slice_step(const std::vector<Slice>& slices, const FileInfo& ref, const Vec& normal,
                  const std::string& where) {
  const Vec step = (*slices.back().position - *slices.front().position) / double(slices.size() - 1);
  const double along = glm::dot(step, normal);
  const double sideways = glm::length(step - along * normal);
  if (sideways > 1e-3 * along) {
    std::ostringstream m;
    m.precision(3);
    m << "the " << slice_unit(ref) << "s are offset sideways as they stack (a gantry tilt of "
      << std::atan2(sideways, along) * 57.29577951308232
      << " degrees); not supported: resample the series first";
    io::fail(where, m.str());
  }
  return along;
}

// The voxel type: as stored (as for NRRD: uint8, int16, uint16 kept,
// others float32), unless a rescale makes other values (`rescaled`): then
// float32, made int16 at the end when every value is an integer in int16's
// range (CT in Hounsfield units; narrow_rescaled).
VoxelType voxel_type(const std::vector<Slice>& slices, const Format& pf, bool& rescaled) {
  rescaled = false;
  for (const Slice& s : slices) rescaled = rescaled || s.slope != 1.0 || s.intercept != 0.0;
  const unsigned bits = pf.GetBitsAllocated();
  const bool is_signed = pf.GetPixelRepresentation() == 1;
  const SampleType stored_as = bits == 8    ? (is_signed ? SampleType::Int8 : SampleType::UInt8)
                               : bits == 16 ? (is_signed ? SampleType::Int16 : SampleType::UInt16)
                                            : (is_signed ? SampleType::Int32 : SampleType::UInt32);
  return rescaled ? VoxelType::Float32 : io::stored_type(stored_as);
}

// The pixel data must hold the frames (raw), or some bytes (compressed),
// before GDCM decodes it.
void check_pixel_data_sizes(const std::vector<const FileInfo*>& files) {
  const FileInfo& ref = *files.front();
  const unsigned bits = ref.format.GetBitsAllocated();
  for (const FileInfo* f : files) {
    const std::uint64_t need = std::uint64_t(ref.columns) * ref.rows * f->frames * (bits / 8);
    if (f->layout.encapsulated ? f->layout.pixel_bytes == 0 : f->layout.pixel_bytes < need) {
      io::fail(f->file, "pixel data of " + std::to_string(f->layout.pixel_bytes) +
                            " bytes where the header needs " +
                            (f->layout.encapsulated ? std::string("some") : std::to_string(need)));
    }
  }
}

// The voxels of a volume as decoded: `data` in the voxel type; for float32,
// whether every value is an integer, and their range.
struct Voxels {
  std::vector<std::byte> data;
  bool integral = true;
  double lo = std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::lowest();
};

// One slice's values, rescaled (slope, intercept), into `out` in `type`.
void rescale_slice(const std::vector<double>& frame, const Slice& s, VoxelType type,
                   std::byte* out, Voxels& voxels) {
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const double v = s.slope * frame[i] + s.intercept;
    if (type == VoxelType::UInt8) {
      out[i] = std::byte(std::uint8_t(v));
    } else if (type == VoxelType::Int16) {
      const std::int16_t t = std::int16_t(v);
      std::memcpy(out + 2 * i, &t, 2);
    } else if (type == VoxelType::UInt16) {
      const std::uint16_t t = std::uint16_t(v);
      std::memcpy(out + 2 * i, &t, 2);
    } else {
      const float t = float(v);
      std::memcpy(out + 4 * i, &t, 4);
      voxels.integral = voxels.integral && v == std::floor(v);
      voxels.lo = std::min(voxels.lo, v);
      voxels.hi = std::max(voxels.hi, v);
    }
  }
}

// Pass 2: the pixels, file by file in position order, straight into the
// volume's type.
Voxels decode_slices(const std::vector<const FileInfo*>& files, const std::vector<Slice>& slices,
                     VoxelType type) {
  const FileInfo& ref = *files.front();
  const Format& pf = ref.format;
  const unsigned bits = pf.GetBitsAllocated();
  const std::size_t per_slice = std::size_t(ref.columns) * ref.rows;
  Voxels voxels;
  voxels.data.resize(per_slice * slices.size() * voxel_size(type));
  std::vector<char> buffer;
  std::string loaded;
  std::vector<double> frame;
  for (std::size_t k = 0; k < slices.size(); ++k) {
    const Slice& s = slices[k];
    if (loaded != s.file) {
      const FileInfo& info = **std::find_if(files.begin(), files.end(),
                                            [&](const FileInfo* f) { return f->file == s.file; });
      load_pixels(info, per_slice, ref.frames, bits, buffer);
      loaded = s.file;
    }
    frame_values(s.file, buffer, std::size_t(s.frame), per_slice, pf, frame);
    rescale_slice(frame, s, type, voxels.data.data() + k * per_slice * voxel_size(type), voxels);
  }
  return voxels;
}

// Rescaled float32 voxels made int16 when every value is an integer in
// int16's range; returns the voxels' type.
VoxelType narrow_rescaled(Voxels& voxels, VoxelType type, bool rescaled) {
  if (!(rescaled && voxels.integral && voxels.lo >= -32768.0 && voxels.hi <= 32767.0)) return type;
  std::vector<std::byte> narrow(voxels.data.size() / 2);
  for (std::size_t i = 0; i < narrow.size() / 2; ++i) {
    float f;
    std::memcpy(&f, voxels.data.data() + 4 * i, 4);
    const std::int16_t t = std::int16_t(f);
    std::memcpy(narrow.data() + 2 * i, &t, 2);
  }
  voxels.data = std::move(narrow);
  return VoxelType::Int16;
}

// The volume, placed in patient coordinates. Voxel (i, j, k): i along a row
// (the row direction, spaced by the distance between columns,
// PixelSpacing[1]), j down a column (PixelSpacing[0]), k along the normal.
Volume build_volume(const std::string& where, const FileInfo& ref, const SliceAxes& axes,
                    double along, const std::vector<Slice>& slices, VoxelType type,
                    std::vector<std::byte> data, Log* log) {
  io::GridPlacement placement;
  placement.axes[0] = axes.row * (*ref.pixel_spacing)[1];
  placement.axes[1] = axes.col * (*ref.pixel_spacing)[0];
  placement.axes[2] = axes.normal * along;
  placement.origin = *slices.front().position;
  const glm::ivec3 grid{int(ref.columns), int(ref.rows), int(slices.size())};
  return io::place_volume(where, "ImageOrientationPatient", grid, placement, type,
                          std::move(data), log);
}

}  // namespace

bool io::looks_like_dicom(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[132];
  return in.read(magic, sizeof magic) && std::memcmp(magic + 128, "DICM", 4) == 0;
}

Volume read_dicom(const std::string& path, const ReadOptions& options) {
  std::error_code ec;
  const bool is_dir = fs::is_directory(path, ec);
  if (!is_dir) io::check_readable_file(path);
  std::unique_lock<std::mutex> lock(gdcm_mutex());
  quiet_gdcm();
  Log* log = options.log;

  const std::optional<FileInfo> given = given_file(path, is_dir);
  const std::vector<FileInfo> infos =
      read_headers(gather_files(path, is_dir, given), path, given, log);
  const std::vector<const FileInfo*> files =
      choose_series(infos, path, is_dir, given, options.series, log);

  // One geometry for the whole series.
  const FileInfo& ref = *files.front();
  check_pixel_format(files, path);
  const SliceAxes axes = slice_axes(ref);
  check_files_agree(files);

  std::vector<Slice> slices = series_slices(files, path, is_dir);
  const std::string where = ref.frames > 1 ? ref.file : path;
  sort_slices(slices, ref, axes.normal, where);
  const double along = slice_step(slices, ref, axes.normal, where);

  bool rescaled = false;
  const VoxelType type = voxel_type(slices, ref.format, rescaled);
  const std::uint64_t dims[3] = {ref.columns, ref.rows, slices.size()};
  io::check_volume_size(where, dims, ref.format.GetBitsAllocated() / 8, voxel_size(type),
                        ref.format.name());
  check_pixel_data_sizes(files);
  Voxels voxels = decode_slices(files, slices, type);
  lock.unlock();

  const VoxelType out_type = narrow_rescaled(voxels, type, rescaled);
  return build_volume(where, ref, axes, along, slices, out_type, std::move(voxels.data), log);
}

}  // namespace clrender
