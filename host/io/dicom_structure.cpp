// The structure of a DICOM file, checked before GDCM sees it.
//
// Debian's GDCM is built with its assertions on (some 1900 in the parser
// and codecs), so a malformed file aborts the whole process instead of
// failing a read: fuzz_dicom found one after eight inputs. This walk, of
// clrender's own, lets through only Part 10 files whose every element is
// well formed: the preamble and "DICM"; a file meta group of explicit VR
// little endian elements naming a transfer syntax clrender reads; then
// every data element (in that syntax), nested sequences and items, and
// encapsulated pixel data fragments, each length inside its parent and the
// file, tags ascending, undefined lengths only where DICOM allows them and
// closed by their delimiters, at most 16 levels deep. Values are skipped,
// not read, so the walk costs a few small reads per element.
#include <clrender/error.hpp>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <string>

#include "io/volume_io.hpp"

namespace clrender::io {
namespace {

constexpr std::uint32_t kUndefined = 0xffffffffu;
constexpr int kMaxDepth = 16;

enum class Syntax { ImplicitLittle, ExplicitLittle, ExplicitBig, Encapsulated };

struct TransferSyntaxName {
  const char* uid;
  Syntax syntax;
};
// What GDCM decodes and clrender reads (deflate is not among them).
constexpr TransferSyntaxName kSyntaxes[] = {
    {"1.2.840.10008.1.2", Syntax::ImplicitLittle},
    {"1.2.840.10008.1.2.1", Syntax::ExplicitLittle},
    {"1.2.840.10008.1.2.2", Syntax::ExplicitBig},
    {"1.2.840.10008.1.2.5", Syntax::Encapsulated},     // RLE
    {"1.2.840.10008.1.2.4.50", Syntax::Encapsulated},  // JPEG baseline
    {"1.2.840.10008.1.2.4.51", Syntax::Encapsulated},  // JPEG extended
    {"1.2.840.10008.1.2.4.57", Syntax::Encapsulated},  // JPEG lossless
    {"1.2.840.10008.1.2.4.70", Syntax::Encapsulated},  // JPEG lossless SV1
    {"1.2.840.10008.1.2.4.80", Syntax::Encapsulated},  // JPEG-LS lossless
    {"1.2.840.10008.1.2.4.81", Syntax::Encapsulated},  // JPEG-LS near-lossless
    {"1.2.840.10008.1.2.4.90", Syntax::Encapsulated},  // JPEG 2000 lossless
    {"1.2.840.10008.1.2.4.91", Syntax::Encapsulated},  // JPEG 2000
};

// VRs whose explicit length field is 4 bytes (after two reserved bytes).
bool long_vr(const char vr[2]) {
  static const char* const kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                      "SV", "UC", "UN", "UR", "UT", "UV"};
  for (const char* v : kLong) {
    if (vr[0] == v[0] && vr[1] == v[1]) return true;
  }
  return false;
}

bool known_vr(const char vr[2]) {
  static const char* const kAll[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT",
                                     "FD", "FL", "IS", "LO", "LT", "PN", "SH",
                                     "SL", "SS", "ST", "TM", "UI", "UL", "US"};
  if (long_vr(vr)) return true;
  for (const char* v : kAll) {
    if (vr[0] == v[0] && vr[1] == v[1]) return true;
  }
  return false;
}

// The attributes that clrender or GDCM read as typed values (GDCM's
// Attribute<> asserts when an explicit VR differs from the dictionary's)
// or parse as sequences: in an explicit VR syntax each must carry one of
// its dictionary VRs, or UN; a sequence must be SQ (or UN of undefined
// length, whose items this walk checks). In the implicit syntax a
// sequence of defined length must hold well-formed items (GDCM parses
// its bytes as items when clrender asks for them).
struct TypedAttribute {
  std::uint32_t tag;
  const char* vrs;  // one or more two-letter VRs
  const char* name;
};
constexpr TypedAttribute kTyped[] = {
    {0x00080008u, "CS", "ImageType"},
    {0x00080016u, "UI", "SOPClassUID"},
    {0x00080018u, "UI", "SOPInstanceUID"},
    {0x00080060u, "CS", "Modality"},
    {0x0008103eu, "LO", "SeriesDescription"},
    {0x00180050u, "DS", "SliceThickness"},
    {0x00180088u, "DS", "SpacingBetweenSlices"},
    {0x00181164u, "DS", "ImagerPixelSpacing"},
    {0x0020000du, "UI", "StudyInstanceUID"},
    {0x0020000eu, "UI", "SeriesInstanceUID"},
    {0x00200013u, "IS", "InstanceNumber"},
    {0x00200032u, "DS", "ImagePositionPatient"},
    {0x00200037u, "DS", "ImageOrientationPatient"},
    {0x00209113u, "SQ", "PlanePositionSequence"},
    {0x00209116u, "SQ", "PlaneOrientationSequence"},
    {0x00280002u, "US", "SamplesPerPixel"},
    {0x00280004u, "CS", "PhotometricInterpretation"},
    {0x00280006u, "US", "PlanarConfiguration"},
    {0x00280008u, "IS", "NumberOfFrames"},
    {0x00280010u, "US", "Rows"},
    {0x00280011u, "US", "Columns"},
    {0x00280030u, "DS", "PixelSpacing"},
    {0x00280034u, "IS", "PixelAspectRatio"},
    {0x00280100u, "US", "BitsAllocated"},
    {0x00280101u, "US", "BitsStored"},
    {0x00280102u, "US", "HighBit"},
    {0x00280103u, "US", "PixelRepresentation"},
    {0x00280106u, "USSS", "SmallestImagePixelValue"},
    {0x00280107u, "USSS", "LargestImagePixelValue"},
    {0x00280120u, "USSS", "PixelPaddingValue"},
    {0x00281050u, "DS", "WindowCenter"},
    {0x00281051u, "DS", "WindowWidth"},
    {0x00281052u, "DS", "RescaleIntercept"},
    {0x00281053u, "DS", "RescaleSlope"},
    {0x00281054u, "LO", "RescaleType"},
    {0x00281101u, "USSS", "RedPaletteColorLookupTableDescriptor"},
    {0x00281102u, "USSS", "GreenPaletteColorLookupTableDescriptor"},
    {0x00281103u, "USSS", "BluePaletteColorLookupTableDescriptor"},
    {0x00282110u, "CS", "LossyImageCompression"},
    {0x00289110u, "SQ", "PixelMeasuresSequence"},
    {0x00289145u, "SQ", "PixelValueTransformationSequence"},
    {0x3004000cu, "DS", "GridFrameOffsetVector"},
    {0x3004000eu, "DS", "DoseGridScaling"},
    {0x52009229u, "SQ", "SharedFunctionalGroupsSequence"},
    {0x52009230u, "SQ", "PerFrameFunctionalGroupsSequence"},
};

const TypedAttribute* typed_attribute(std::uint32_t tag) {
  for (const TypedAttribute& t : kTyped) {
    if (t.tag == tag) return &t;
  }
  return nullptr;
}

std::string tag_text(std::uint32_t tag) {
  static const char* const hex = "0123456789ABCDEF";
  std::string s = "(0000,0000)";
  for (int k = 0; k < 4; ++k) {
    s[std::size_t(1 + k)] = hex[(tag >> (28 - 4 * k)) & 0xf];
    s[std::size_t(6 + k)] = hex[(tag >> (12 - 4 * k)) & 0xf];
  }
  return s;
}

class Walker {
 public:
  Walker(const std::string& path, std::uint64_t size)
      : path_(path), size_(size), in_(path, std::ios::binary) {
    if (!in_) fail(path, "cannot read: cannot open");
  }

  void check() {
    char head[132];
    if (size_ < 132 || !read(0, head, 132) || std::memcmp(head + 128, "DICM", 4) != 0) {
      fail_structure(0, "not a DICOM Part 10 file (no \"DICM\" after the 128-byte preamble)");
    }
    const std::uint64_t data_start = meta(132);
    layout_.big_endian = syntax_ == Syntax::ExplicitBig;
    layout_.encapsulated = syntax_ == Syntax::Encapsulated;
    walk(data_start, size_, 0, syntax_ == Syntax::ImplicitLittle, syntax_ == Syntax::ExplicitBig);
  }

  const DicomLayout& layout() const { return layout_; }

 private:
  [[noreturn]] void fail_structure(std::uint64_t at, const std::string& why) const {
    fail(path_, "malformed DICOM at byte " + std::to_string(at) + ": " + why);
  }

  bool read(std::uint64_t at, char* out, std::size_t n) {
    if (at + n > size_) return false;
    in_.clear();
    in_.seekg(std::streamoff(at));
    return bool(in_.read(out, std::streamsize(n)));
  }

  static std::uint16_t u16(const char* p, bool big) {
    const auto* b = reinterpret_cast<const unsigned char*>(p);
    return big ? std::uint16_t(b[0] << 8 | b[1]) : std::uint16_t(b[1] << 8 | b[0]);
  }
  static std::uint32_t u32(const char* p, bool big) {
    const auto* b = reinterpret_cast<const unsigned char*>(p);
    return big ? std::uint32_t(b[0]) << 24 | std::uint32_t(b[1]) << 16 | std::uint32_t(b[2]) << 8 |
                     b[3]
               : std::uint32_t(b[3]) << 24 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[1]) << 8 |
                     b[0];
  }

  // One element's header at `at`: tag, VR (explicit syntaxes), value
  // length and where the value starts. `what` names the part in errors.
  struct Header {
    std::uint16_t group = 0, element = 0;
    char vr[2] = {0, 0};
    std::uint64_t length = 0, value_at = 0;
  };
  Header header(std::uint64_t at, bool implicit, bool big, const char* what) {
    char e[12];
    if (!read(at, e, 8)) fail_structure(at, std::string(what) + " runs past the file");
    Header h;
    h.group = u16(e, big);
    h.element = u16(e + 2, big);
    if (implicit || h.group == 0xfffe) {
      h.length = u32(e + 4, big);
      h.value_at = at + 8;
      return h;
    }
    h.vr[0] = e[4];
    h.vr[1] = e[5];
    if (!known_vr(h.vr)) fail_structure(at, std::string(what) + " without a valid VR");
    if (long_vr(h.vr)) {
      if (!read(at, e, 12)) fail_structure(at, std::string(what) + " runs past the file");
      h.length = u32(e + 8, big);
      h.value_at = at + 12;
    } else {
      h.length = u16(e + 6, big);
      h.value_at = at + 8;
    }
    return h;
  }

  // The file meta group (0002,xxxx), explicit VR little endian; returns
  // where the data set starts and sets the transfer syntax.
  std::uint64_t meta(std::uint64_t at) {
    std::string uid;
    std::uint32_t last = 0;
    std::uint64_t group_end = 0;
    while (true) {
      char e[8];
      if (!read(at, e, 8)) fail_structure(at, "the file meta group ends early");
      if (u16(e, false) != 0x0002) break;
      const Header h = header(at, false, false, "a file meta element");
      const std::uint16_t element = h.element;
      const std::uint32_t tag = std::uint32_t(h.group) << 16 | element;
      if (last && tag <= last) fail_structure(at, "file meta elements out of order");
      last = tag;
      const std::uint64_t length = h.length, value_at = h.value_at;
      if (length == kUndefined || value_at + length > size_) {
        fail_structure(at, "a file meta element's length runs past the file");
      }
      if (element == 0x0000 && length == 4) {
        char v[4];
        if (!read(value_at, v, 4)) fail_structure(at, "the file meta group ends early");
        group_end = value_at + 4 + u32(v, false);
      }
      if (element == 0x0010) {
        if (length > 64) fail_structure(at, "TransferSyntaxUID longer than a UID");
        uid.assign(std::size_t(length), '\0');
        if (length && !read(value_at, &uid[0], std::size_t(length)))
          fail_structure(at, "short read");
        while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
      }
      at = value_at + length;
    }
    if (group_end && group_end != at) {
      fail_structure(at, "the file meta group's length (0002,0000) does not match its elements");
    }
    if (uid.empty()) fail_structure(at, "no TransferSyntaxUID (0002,0010)");
    bool found = false;
    for (const TransferSyntaxName& t : kSyntaxes) {
      if (uid == t.uid) {
        syntax_ = t.syntax;
        found = true;
      }
    }
    if (!found) fail(path_, "transfer syntax " + uid + " is not supported");
    layout_.rle = uid == "1.2.840.10008.1.2.5";
    return at;
  }

  // The elements of one data set in [at, end) (end: the parent's end, or
  // size_ for an undefined length, then closed by an item delimiter).
  // Returns where the data set ended.
  std::uint64_t walk(std::uint64_t at, std::uint64_t end, int depth, bool implicit, bool big,
                     bool delimited = false) {
    if (depth > kMaxDepth) fail_structure(at, "sequences nested deeper than 16");
    std::uint32_t last = 0;
    bool first = true;
    while (at < end) {
      const Header h = header(at, implicit, big, "an element");
      const std::uint16_t group = h.group, element = h.element;
      const std::uint32_t tag = std::uint32_t(group) << 16 | element;
      if (group == 0xfffe) {
        if (element == 0xe00d && delimited) {
          if (h.length != 0) fail_structure(at, "an item delimiter with a length");
          return at + 8;
        }
        fail_structure(at, "an item tag where a data element belongs");
      }
      if (group == 0x0002 && depth == 0) fail_structure(at, "a file meta element in the data set");
      if (!first && tag <= last) fail_structure(at, "data elements out of order");
      first = false;
      last = tag;
      const std::uint64_t length = h.length, value_at = h.value_at;
      const char* vr = h.vr;
      const bool pixel_data = tag == 0x7fe00010u;  // also an icon's, in an item
      const TypedAttribute* typed = typed_attribute(tag);
      const bool typed_sq = typed && std::strcmp(typed->vrs, "SQ") == 0;
      if (typed && !implicit) {
        bool ok = vr[0] == 'U' && vr[1] == 'N' && (!typed_sq || length == kUndefined);
        for (const char* v = typed->vrs; *v && !ok; v += 2) ok = vr[0] == v[0] && vr[1] == v[1];
        if (!ok) {
          fail_structure(at, tag_text(tag) + " " + typed->name + " with VR " + vr[0] + vr[1] +
                                 " (must be " +
                                 (std::strlen(typed->vrs) == 4
                                      ? std::string(typed->vrs, 2) + " or " + (typed->vrs + 2)
                                      : std::string(typed->vrs)) +
                                 ")");
        }
      }
      if (pixel_data && !implicit && length != kUndefined) {
        const bool bytes =
            (vr[0] == 'O' && (vr[1] == 'B' || vr[1] == 'W')) || (vr[0] == 'U' && vr[1] == 'N');
        if (!bytes) {
          fail_structure(at, std::string("(7FE0,0010) PixelData with VR ") + vr[0] + vr[1] +
                                 " (must be OB or OW)");
        }
      }
      if (pixel_data && depth == 0) {
        layout_.has_pixels = true;
        layout_.pixel_bytes = length == kUndefined ? 0 : length;
      }
      if (length == kUndefined) {
        const bool sq =
            implicit || (vr[0] == 'S' && vr[1] == 'Q') || (vr[0] == 'U' && vr[1] == 'N');
        if (pixel_data && syntax_ == Syntax::Encapsulated) {
          // Fragments are bytes: GDCM asserts on any other VR here.
          const bool bytes = implicit || (vr[0] == 'O' && (vr[1] == 'B' || vr[1] == 'W')) ||
                             (vr[0] == 'U' && vr[1] == 'N');
          if (!bytes) {
            fail_structure(at, std::string("encapsulated pixel data with VR ") + vr[0] + vr[1] +
                                   " (must be OB or OW)");
          }
          at = fragments(value_at, big, depth == 0);
        } else if (sq && !pixel_data) {
          // UN of undefined length holds implicit VR little endian items.
          const bool un = !implicit && vr[0] == 'U';
          at = sequence(value_at, size_, depth + 1, implicit || un, big && !un, true);
        } else {
          fail_structure(at, "an undefined length where DICOM allows none");
        }
      } else {
        if (value_at + length > end) fail_structure(at, "an element's length runs past its parent");
        if (pixel_data && syntax_ == Syntax::Encapsulated) {
          fail_structure(at, "compressed pixel data of defined length (it must be encapsulated)");
        }
        if ((!implicit && vr[0] == 'S' && vr[1] == 'Q') || (implicit && typed_sq)) {
          sequence(value_at, value_at + length, depth + 1, implicit, big, false);
        }
        at = value_at + length;
      }
    }
    if (delimited) fail_structure(at, "an item of undefined length without its delimiter");
    if (at != end) fail_structure(at, "an element runs past its parent");
    return at;
  }

  // The items of a sequence in [at, end); `delimited`: undefined length,
  // closed by a sequence delimiter. Returns where it ended.
  std::uint64_t sequence(std::uint64_t at, std::uint64_t end, int depth, bool implicit, bool big,
                         bool delimited) {
    if (depth > kMaxDepth) fail_structure(at, "sequences nested deeper than 16");
    while (at < end) {
      char e[8];
      if (!read(at, e, 8)) fail_structure(at, "an item runs past the file");
      const std::uint16_t group = u16(e, big), element = u16(e + 2, big);
      const std::uint32_t length = u32(e + 4, big);
      if (group != 0xfffe) fail_structure(at, "a sequence holds something other than items");
      if (element == 0xe0dd) {
        if (!delimited || length != 0) fail_structure(at, "a misplaced sequence delimiter");
        return at + 8;
      }
      if (element != 0xe000) fail_structure(at, "a sequence holds something other than items");
      if (length == kUndefined) {
        at = walk(at + 8, size_, depth, implicit, big, true);
      } else {
        if (at + 8 + length > end) fail_structure(at, "an item's length runs past its sequence");
        walk(at + 8, at + 8 + length, depth, implicit, big, false);
        at += 8 + length;
      }
    }
    if (delimited) fail_structure(at, "a sequence of undefined length without its delimiter");
    if (at != end) fail_structure(at, "an item runs past its sequence");
    return at;
  }

  // Encapsulated pixel data: items of defined length (the first the offset
  // table), then the sequence delimiter.
  std::uint64_t fragments(std::uint64_t at, bool big, bool top) {
    int count = 0;
    while (true) {
      char e[8];
      if (!read(at, e, 8)) fail_structure(at, "encapsulated pixel data without its delimiter");
      const std::uint16_t group = u16(e, big), element = u16(e + 2, big);
      const std::uint32_t length = u32(e + 4, big);
      if (group == 0xfffe && element == 0xe0dd) {
        if (length != 0) fail_structure(at, "a sequence delimiter with a length");
        if (count < 2) fail_structure(at, "encapsulated pixel data without a fragment");
        return at + 8;
      }
      if (group != 0xfffe || element != 0xe000 || length == kUndefined || at + 8 + length > size_) {
        fail_structure(at, "a malformed fragment of encapsulated pixel data");
      }
      if (top && count > 0) layout_.pixel_bytes += length;  // the first: the offset table
      at += 8 + length;
      ++count;
    }
  }

  const std::string& path_;
  std::uint64_t size_;
  std::ifstream in_;
  Syntax syntax_ = Syntax::ExplicitLittle;
  DicomLayout layout_;
};

}  // namespace

DicomLayout check_dicom_structure(const std::string& path, std::uint64_t size) {
  Walker walker(path, size);
  walker.check();
  return walker.layout();
}

}  // namespace clrender::io
