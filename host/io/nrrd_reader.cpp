// NRRD volumes through teem's nrrd library.
#include <fcntl.h>
#include <sys/stat.h>
#include <teem/nrrd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/warn.hpp"
#include "io/volume_io.hpp"

namespace clrender {
namespace {

using io::fail;
using io::kMaxVolumeBytes;

// biff keeps its messages in process-wide state, so two threads loading at
// once would read each other's errors.
std::mutex& teem_mutex() {
  static std::mutex m;
  return m;
}

struct NrrdDeleter {
  void operator()(Nrrd* n) const { nrrdNuke(n); }
};
struct IoStateDeleter {
  void operator()(NrrdIoState* nio) const {
    // With keepNrrdDataFileOpen the caller owns the data file teem left open.
    if (nio->dataFile) std::fclose(nio->dataFile);
    nrrdIoStateNix(nio);
  }
};
using NrrdPtr = std::unique_ptr<Nrrd, NrrdDeleter>;
using IoStatePtr = std::unique_ptr<NrrdIoState, IoStateDeleter>;

NrrdPtr new_nrrd() {
  NrrdPtr n(nrrdNew());
  if (!n) throw InputError("nrrd: out of memory");
  return n;
}

// Drops teem's "[nrrd] function: " prefix; the function name means nothing
// to a user.
std::string strip_teem_prefix(std::string line) {
  line = io::trim(line);
  if (line.rfind("[nrrd]", 0) == 0) line = io::trim(line.substr(6));
  std::size_t i = 0;
  while (i < line.size() && (std::isalnum(static_cast<unsigned char>(line[i])) || line[i] == '_')) {
    ++i;
  }
  if (i > 0 && line.compare(i, 1, ":") == 0) line = io::trim(line.substr(i + 1));
  return line;
}

// biff prints the outermost caller first and the failing call last, one line
// each. The last line says what actually went wrong; the header parser's
// "trouble parsing FIELD info" line, if any, says where, so it is kept as a
// "FIELD: " prefix.
std::string most_specific_line(const std::string& text) {
  std::string best, field;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    line = strip_teem_prefix(line);
    if (line.empty()) continue;
    best = line;
    const std::string marker = "trouble parsing ";
    const auto at = line.find(marker);
    const auto end = line.find(" info", at == std::string::npos ? 0 : at);
    if (at != std::string::npos && end != std::string::npos) {
      field = line.substr(at + marker.size(), end - at - marker.size());
    }
  }
  if (best.empty()) return "unknown teem error";
  if (!field.empty() && best.rfind(field, 0) != 0) best = field + ": " + best;
  // One printable line of sane length, whatever bytes a broken header held.
  for (char& c : best) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  constexpr std::size_t kMaxLength = 300;
  if (best.size() > kMaxLength) best = best.substr(0, kMaxLength) + "...";
  return best;
}

// Takes (and clears) teem's pending error for the nrrd library as one line.
std::string take_teem_error() {
  char* err = biffGetDone(NRRD);
  std::string text = err ? err : "";
  std::free(err);
  return most_specific_line(text);
}

// nrrdLoad would also accept PNM, PNG, VTK and plain-text numbers (and leaks
// memory on some of those error paths); this reader promises NRRD only, and
// every NRRD file, attached or detached, starts with the "NRRD000N" magic.
void check_nrrd_magic(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) fail(path, std::string("cannot read: ") + std::strerror(errno));
  char magic[4] = {0, 0, 0, 0};
  const std::size_t got = std::fread(magic, 1, sizeof magic, f);
  std::fclose(f);
  if (got != sizeof magic || std::memcmp(magic, "NRRD", 4) != 0) {
    fail(path, "not a NRRD file (it does not start with the NRRD magic)");
  }
}

// teem opens a detached header's data files itself, and opening a FIFO
// blocks until a writer comes, so the names in the "data file" field are
// checked before teem sees the header: each must be a regular file when it
// exists (teem reports missing ones). The field is one name, "LIST" with the
// names on the lines after the header, or "FORMAT MIN MAX STEP [SUBDIM]";
// teem passes FORMAT to sprintf, so it must hold exactly one %d conversion.
void check_named_data_files(const std::string& path) {
  namespace fs = std::filesystem;
  // A header is text of modest size; 1 MiB bounds the scan of any file.
  std::string head(std::size_t(1) << 20, '\0');
  {
    std::ifstream file(path, std::ios::binary);
    file.read(head.data(), std::streamsize(head.size()));
    head.resize(std::size_t(file.gcount()));
  }
  std::istringstream in(head);
  const fs::path folder = fs::path(path).parent_path();
  auto check = [&](const std::string& name) {
    if (name.empty()) return;
    const fs::path p = fs::path(name).is_absolute() ? fs::path(name) : folder / name;
    struct stat st;
    if (::stat(p.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
      fail(path, "data file: '" + name + "' is not a regular file");
    }
  };
  std::string line;
  for (std::size_t n = 0; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (n > 0 && line.empty()) return;  // end of the header; attached data follows
    const auto colon = line.find(':');
    const std::string key = io::lower(line.substr(0, colon));
    if (colon == std::string::npos || line[0] == '#' || (key != "data file" && key != "datafile")) {
      continue;
    }
    std::istringstream words(line.substr(colon + 1));
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    if (w.empty()) return;
    if (w[0] == "LIST") {
      while (std::getline(in, line)) check(io::trim(line));
    } else if (w.size() == 1) {
      check(w[0]);
    } else {
      // FORMAT MIN MAX STEP [SUBDIM]: exactly one %[0][width]d, no other %.
      const std::string& format = w[0];
      std::size_t conversions = 0;
      bool ok = true;
      for (std::size_t i = 0; i < format.size(); ++i) {
        if (format[i] != '%') continue;
        std::size_t j = i + 1;
        while (j < format.size() && std::isdigit(static_cast<unsigned char>(format[j]))) ++j;
        if (j < format.size() && format[j] == 'd' && j - i <= 4) {
          ++conversions;
          i = j;
        } else {
          ok = false;
        }
      }
      if (!ok || conversions != 1) {
        fail(path, "data file: the name format '" + format + "' must hold exactly one %d");
      }
      long lo = 0, hi = 0, step = 0;
      if (w.size() < 4 || !(std::istringstream(w[1]) >> lo) || !(std::istringstream(w[2]) >> hi) ||
          !(std::istringstream(w[3]) >> step) || step == 0 || (hi - lo) / step < 0 ||
          (hi - lo) / step > 1000000) {
        return;  // teem words the error
      }
      for (long i = lo; step > 0 ? i <= hi : i >= hi; i += step) {
        char name[4096];
        std::snprintf(name, sizeof name, format.c_str(), int(i));
        check(name);
      }
    }
    return;
  }
}

// What read_nrrd needs from a header, checked before any data is read.
struct Layout {
  glm::ivec3 dims{0};
  io::GridPlacement placement;  // unit spacing unless the header says otherwise
  int teem_type = nrrdTypeUnknown;
  VoxelType voxel_type = VoxelType::Float32;
  bool convert = false;     // teem_type is not stored as is
  unsigned first_axis = 0;  // 1 when a leading axis of size 1 is skipped
};

// The sample type of a layout whose type is stored as it is (none where
// teem converts).
std::optional<SampleType> sample_type_of(const Layout& layout);

// Kept types map one to one; every other scalar type becomes float32 (an
// approximation for 32/64-bit integers and doubles, exact for int8).
bool voxel_type_for(int teem_type, VoxelType* out) {
  switch (teem_type) {
    case nrrdTypeUChar:
      *out = VoxelType::UInt8;
      return true;
    case nrrdTypeShort:
      *out = VoxelType::Int16;
      return true;
    case nrrdTypeUShort:
      *out = VoxelType::UInt16;
      return true;
    case nrrdTypeFloat:
      *out = VoxelType::Float32;
      return true;
    default:
      *out = VoxelType::Float32;
      return false;
  }
}

// `warnings`: where warnings go (pass 1 only; nullptr in pass 2);
// `spacings_given`: the header has a spacings field, so a nan in it was
// written, not implied.
Layout check_header(const std::string& path, const Nrrd* n, std::vector<std::string>* warnings,
                    bool spacings_given) {
  Layout out;
  if (n->dim == 4 && n->axis[0].size == 1) {
    out.first_axis = 1;  // e.g. a scalar written as a 1-component vector
  } else if (n->dim != 3) {
    std::ostringstream m;
    m << "dimension is " << n->dim << " (need a 3-D scalar volume)";
    if (n->dim == 4) m << "; axis 0 has size " << n->axis[0].size << ", not 1";
    fail(path, m.str());
  }
  for (unsigned a = 0; a < 3; ++a) {
    const NrrdAxisInfo& ax = n->axis[out.first_axis + a];
    // A 3-D file whose first axis is e.g. "RGB-color" is an image, not a volume.
    if (ax.kind != nrrdKindUnknown && !nrrdKindIsDomain(ax.kind)) {
      std::ostringstream m;
      m << "kinds: axis " << out.first_axis + a << " is '" << airEnumStr(nrrdKind, ax.kind)
        << "' (need a 3-D scalar volume)";
      fail(path, m.str());
    }
    if (ax.size > std::size_t(std::numeric_limits<int>::max())) {
      std::ostringstream m;
      m << "sizes: axis " << out.first_axis + a << " is " << ax.size << " (too large)";
      fail(path, m.str());
    }
    out.dims[a] = static_cast<int>(ax.size);
  }

  if (n->type == nrrdTypeBlock) fail(path, "type is 'block' (need a scalar type)");
  if (n->type <= nrrdTypeUnknown || n->type > nrrdTypeDouble) fail(path, "type is not supported");
  out.teem_type = n->type;
  out.convert = !voxel_type_for(n->type, &out.voxel_type);

  // Both the file's own type and what we store must fit the limit, since teem
  // holds the former while we convert to the latter.
  const std::uint64_t elem =
      std::max<std::uint64_t>(nrrdTypeSize[n->type], voxel_size(out.voxel_type));
  std::uint64_t bytes = elem;
  for (unsigned a = 0; a < 3; ++a) {
    const std::uint64_t s = std::max<std::uint64_t>(out.dims[a], 1);
    if (bytes > kMaxVolumeBytes / s) {
      std::ostringstream m;
      m << "sizes: " << out.dims.x << "x" << out.dims.y << "x" << out.dims.z << " "
        << airEnumStr(nrrdType, n->type) << " voxels exceed the " << (kMaxVolumeBytes >> 30)
        << " GiB limit";
      fail(path, m.str());
    }
    bytes *= s;
  }

  bool warned = !warnings;
  for (unsigned a = 0; a < 3; ++a) {
    const unsigned axis = out.first_axis + a;
    const NrrdAxisInfo& ax = n->axis[axis];
    if (n->spaceDim > 0 && nrrdSpaceVecExists(n->spaceDim, ax.spaceDirection)) {
      const double len = nrrdSpaceVecNorm(n->spaceDim, ax.spaceDirection);
      if (!(std::isfinite(len) && len > 0.0)) {
        std::ostringstream m;
        m << "space directions: axis " << axis << " has length " << len
          << " (must be finite and > 0)";
        fail(path, m.str());
      }
      if (n->spaceDim == 3) {
        // place_volume permutes and flips axis-aligned grids into world axes.
        for (unsigned c = 0; c < 3; ++c) out.placement.axes[a][c] = ax.spaceDirection[c];
      } else {
        if (!warned) {
          warnings->push_back("space has " + std::to_string(n->spaceDim) +
                              " dimensions, not 3; using the space directions' lengths as spacing");
          warned = true;
        }
        out.placement.axes[a][a] = len;
      }
    } else if (std::isnan(ax.spacing)) {
      // NRRD writes "nan" for an unknown spacing (teem also stores a missing
      // spacings field so); the default 1 stands, said aloud if the file said it.
      if (warnings && spacings_given) {
        warnings->push_back("spacings: axis " + std::to_string(axis) +
                            " is nan (unknown); using 1");
      }
    } else if (!(std::isfinite(ax.spacing) && ax.spacing > 0.0)) {
      std::ostringstream m;
      m << "spacings: axis " << axis << " is " << ax.spacing << " (must be finite and > 0)";
      fail(path, m.str());
    } else {
      out.placement.axes[a][a] = ax.spacing;
    }
  }
  if (n->spaceDim > 0 && nrrdSpaceVecExists(n->spaceDim, n->spaceOrigin)) {
    for (unsigned c = 0; c < std::min(n->spaceDim, 3u); ++c) {
      out.placement.origin[c] = n->spaceOrigin[c];
    }
  }
  return out;
}

// The data file teem left open must be a regular file: a FIFO, a terminal or
// /dev/zero named as "data file" would block or never end.
void check_data_file_regular(const std::string& path, const NrrdIoState* nio) {
  if (!nio->dataFile) return;  // several data files (teem keeps none open) or none yet
  struct stat st;
  if (fstat(fileno(nio->dataFile), &st) == 0 && !S_ISREG(st.st_mode)) {
    fail(path, "cannot read data: the data file is not a regular file");
  }
}

// teem's gzip reader (a copy of zlib's old gzio) silently passes through
// bytes that are not a gzip stream at all, as if they were raw, so a
// mislabelled or corrupt file would load as noise. A real stream starts with
// the gzip magic bytes; check them on the data file teem left open.
void check_gzip_magic(const std::string& path, const NrrdIoState* nio) {
  // Without an open file there were several data files; teem keeps none.
  if (nio->encoding != nrrdEncodingGzip || !nio->dataFile) return;
  unsigned char magic[2] = {0, 0};
  const long start = std::ftell(nio->dataFile);
  const std::size_t got = std::fread(magic, 1, 2, nio->dataFile);
  if (got == 0) fail(path, "cannot read: encoding is gzip but there is no data");
  if (got != 2 || magic[0] != 0x1f || magic[1] != 0x8b) {
    fail(path, "cannot read: encoding is gzip but the data is not a gzip stream");
  }
  if (start >= 0) std::fseek(nio->dataFile, start, SEEK_SET);
}

// Deflate cannot compress better than 1032:1 (RFC 1951: a 258-byte match
// costs at least 2 bits).
constexpr std::uint64_t kMaxDeflateRatio = 1032;

// The bytes the file holds can be compared with what the header asks for
// before teem allocates the volume, so a corrupt size field fails here
// instead of in a multi-gigabyte allocation: raw data needs every byte, gzip
// at least 1/1032 of them, hex two characters per byte and ascii one per
// value. Trailing raw bytes are legal but suspicious, so they earn a warning
// (teem's own is silenced).
void check_data_size(const std::string& path, const Nrrd* header, const NrrdIoState* nio,
                     std::vector<std::string>* warnings) {
  // Several data files, or data counted back from the end: teem checks those.
  if (!nio->dataFile || nio->byteSkip < 0) return;
  struct stat st;
  if (fstat(fileno(nio->dataFile), &st) != 0) return;
  const long pos = std::ftell(nio->dataFile);
  if (pos < 0) return;
  const std::uint64_t have =
      std::uint64_t(st.st_size) > std::uint64_t(pos) ? std::uint64_t(st.st_size - pos) : 0;
  const std::uint64_t elements = nrrdElementNumber(header);
  const std::uint64_t need = elements * nrrdElementSize(header);
  std::uint64_t least = 0;  // the fewest encoded bytes that can hold `need`
  if (nio->encoding == nrrdEncodingRaw) {
    least = need;
  } else if (nio->encoding == nrrdEncodingGzip) {
    least = (need + kMaxDeflateRatio - 1) / kMaxDeflateRatio;
  } else if (nio->encoding == nrrdEncodingHex) {
    least = 2 * need;
  } else if (nio->encoding == nrrdEncodingAscii) {
    least = elements;
  } else {
    return;  // bzip2 and others: teem checks while decoding
  }
  if (have < least) {
    std::ostringstream m;
    m << "cannot read " << nio->encoding->name << " data: truncated, " << have
      << " bytes where the header needs ";
    if (nio->encoding == nrrdEncodingRaw) {
      m << need;
    } else {
      m << "at least " << least << " for " << need << " bytes of voxels";
    }
    fail(path, m.str());
  }
  if (nio->encoding == nrrdEncodingRaw && have > need) {
    warnings->push_back(std::to_string(have - need) + " bytes after the voxel data are ignored");
  }
}

std::optional<SampleType> sample_type_of(const Layout& layout) {
  if (layout.convert) return std::nullopt;
  switch (layout.voxel_type) {
    case VoxelType::UInt8:
      return SampleType::UInt8;
    case VoxelType::Int16:
      return SampleType::Int16;
    case VoxelType::UInt16:
      return SampleType::UInt16;
    case VoxelType::Float32:
      return SampleType::Float32;
  }
  return std::nullopt;
}

// teem prints some warnings straight to stderr (e.g. "file not at EOF");
// this reader reports in its own words, so teem stays quiet while it works.
class QuietTeem {
 public:
  QuietTeem() : saved_(nrrdStateVerboseIO) { nrrdStateVerboseIO = 0; }
  ~QuietTeem() { nrrdStateVerboseIO = saved_; }
  QuietTeem(const QuietTeem&) = delete;
  QuietTeem& operator=(const QuietTeem&) = delete;

 private:
  int saved_;
};

// What pass 1 (the header alone) finds.
struct Header {
  Layout layout;
  std::string encoding = "the";  // for messages: "cannot read gzip data: ..."
  // Raw data in one file, of a type stored as it is: where the voxels lie
  // (with a descriptor of its own, valid once teem's is closed), to be read
  // straight into voxel memory, whole or a box (io::read_voxel_file).
  std::optional<io::VoxelFile> file;
  std::string not_direct;  // why not, where `file` is empty
};

// Pass 1, under the teem lock: the header only, so sizes are checked before
// anything is allocated. For detached headers teem also checks the data
// file opens. Warnings are collected in `warnings`.
Header read_header(const std::string& path, std::vector<std::string>* warnings) {
  const std::lock_guard<std::mutex> lock(teem_mutex());
  const QuietTeem quiet;
  Header h;
  NrrdPtr header = new_nrrd();
  IoStatePtr nio(nrrdIoStateNew());
  if (!nio) throw InputError(path + ": out of memory");
  nrrdIoStateSet(nio.get(), nrrdIoStateSkipData, AIR_TRUE);
  // Leaves the (single) data file open at the start of its data, for
  // check_data_file_regular, check_gzip_magic and check_data_size.
  nrrdIoStateSet(nio.get(), nrrdIoStateKeepNrrdDataFileOpen, AIR_TRUE);
  if (nrrdLoad(header.get(), path.c_str(), nio.get())) {
    // On some failures after the header was parsed (e.g. kinds that
    // disagree with sizes) teem closes the file dataFile still names (the
    // header itself, for attached data); closing it again was a double
    // free (found by tests/fuzz/fuzz_nrrd). Forget it: at worst one
    // descriptor of a detached data file stays open per failed read.
    nio->dataFile = nullptr;
    fail(path, "cannot read: " + take_teem_error());
  }
  // teem also reads PNM, VTK and plain text; this reader promises NRRD only.
  if (nio->format != nrrdFormatNRRD) {
    fail(path, std::string("not a NRRD file (teem sees format '") +
                   (nio->format ? nio->format->name : "unknown") + "')");
  }
  if (nio->encoding && nio->encoding != nrrdEncodingUnknown) h.encoding = nio->encoding->name;
  h.layout = check_header(path, header.get(), warnings,
                          /*spacings_given=*/nio->seen[nrrdField_spacings] != 0);
  check_data_file_regular(path, nio.get());
  check_gzip_magic(path, nio.get());
  check_data_size(path, header.get(), nio.get(), warnings);
  const std::optional<SampleType> type = sample_type_of(h.layout);
  const long pos = nio->dataFile ? std::ftell(nio->dataFile) : -1;
  if (nio->encoding != nrrdEncodingRaw) {
    h.not_direct = h.encoding + " encoding";
  } else if (!nio->dataFile) {
    h.not_direct = "several data files";
  } else if (nio->byteSkip < 0) {
    h.not_direct = "byte skip -1 (data counted back from the end)";
  } else if (!type) {
    h.not_direct = std::string("type ") + airEnumStr(nrrdType, h.layout.teem_type) +
                   " is converted to float32";
  } else if (io::sample_size(*type) > 1 && nio->endian != airEndianLittle &&
             nio->endian != airEndianBig) {
    h.not_direct = "no byte order";
  } else if (pos < 0) {
    h.not_direct = "the data's offset is unknown";
  } else {
    io::VoxelFile f;
    f.file = path;
    f.fd = io::FileHandle(::fcntl(fileno(nio->dataFile), F_DUPFD_CLOEXEC, 0));
    if (f.fd.get() < 0) fail(path, std::string("cannot read data: ") + std::strerror(errno));
    f.offset = std::uint64_t(pos);
    f.dims = h.layout.dims;
    f.type = *type;
    f.order = nio->endian == airEndianBig ? ByteOrder::Big : ByteOrder::Little;
    f.placement = h.layout.placement;
    f.field = "space directions";
    h.file = std::move(f);
  }
  return h;
}

// The header of `path` after every check, with its warnings said to `log`
// (also when it fails, as they were when they went straight to stderr),
// once the teem lock is released, so a Log's callback never runs under it.
Header nrrd_header(const std::string& path, Log* log) {
  io::check_readable_file(path);
  check_nrrd_magic(path);
  check_named_data_files(path);
  std::vector<std::string> warnings;
  const auto say = [&] {
    for (const std::string& text : warnings) detail::warn(log, path, text);
  };
  try {
    Header h = read_header(path, &warnings);
    say();
    return h;
  } catch (...) {
    say();
    throw;
  }
}

// Pass 2, under the teem lock: the voxels as layout.voxel_type, through
// teem, which decodes, checks the byte count against the header (raw and
// gzip alike) and swaps to native byte order.
io::Voxels load_voxels(const std::string& path, const Header& h) {
  const std::lock_guard<std::mutex> lock(teem_mutex());
  const QuietTeem quiet;
  const Layout& layout = h.layout;
  NrrdPtr full = new_nrrd();
  if (nrrdLoad(full.get(), path.c_str(), nullptr)) {
    fail(path, "cannot read " + h.encoding + " data: " + take_teem_error());
  }
  // The file could have changed between the passes; never trust pass 1 blindly.
  const Layout again = check_header(path, full.get(), nullptr, false);
  if (again.dims != layout.dims || again.teem_type != layout.teem_type || !full->data) {
    fail(path, "cannot read data: file changed while reading");
  }

  const Nrrd* src = full.get();
  NrrdPtr converted;
  if (layout.convert) {
    converted = new_nrrd();
    if (nrrdConvert(converted.get(), full.get(), nrrdTypeFloat)) {
      fail(path, std::string("cannot convert ") + airEnumStr(nrrdType, layout.teem_type) +
                     " to float32: " + take_teem_error());
    }
    src = converted.get();
  }

  const std::size_t count =
      std::size_t(layout.dims.x) * std::size_t(layout.dims.y) * std::size_t(layout.dims.z);
  const std::size_t bytes = count * voxel_size(layout.voxel_type);
  if (nrrdElementNumber(src) != count || nrrdElementSize(src) != voxel_size(layout.voxel_type)) {
    fail(path, "cannot read data: unexpected data size");
  }
  std::shared_ptr<std::byte> data = io::allocate_voxels(path, bytes);
  if (bytes) std::memcpy(data.get(), src->data, bytes);
  converted.reset();
  full.reset();
  return {std::move(data), bytes};
}

}  // namespace

Volume read_nrrd(const std::string& path, const ReadOptions& options) {
  const Header h = nrrd_header(path, options.log);
  if (h.file) return io::read_voxel_file(path, *h.file, options.log);
  // The Volume's own checks need no teem state.
  return io::place_volume(path, "space directions", h.layout.dims, h.layout.placement,
                          h.layout.voxel_type, load_voxels(path, h), options.log);
}

namespace io {

std::optional<VoxelFile> nrrd_voxel_file(const std::string& path, Log* log, std::string* why_not) {
  Header h = nrrd_header(path, log);
  if (!h.file) *why_not = h.not_direct;
  return std::move(h.file);
}

}  // namespace io

}  // namespace clrender
