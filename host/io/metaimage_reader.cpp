// MetaImage volumes (.mhd + data file, .mha): clrender's own header parser,
// and the data through the raw readers' path (io::read_bytes, inflate_bytes,
// decode_samples). It replaced ITK's MetaIO, which trusted the header
// (fuzzing crashed or hung it six ways) and reported bad data only on
// std::cerr.
//
// The header is `Key = Value` lines up to ElementDataFile, which ends it.
// The parser is strict where MetaIO guessed: a key is a name, each value
// is parsed whole (DimSize holds exactly NDims integers, TransformMatrix
// NDims² numbers), a key may appear once, NDims comes before what depends
// on it. Keys clrender has no use for (Comment, Name, CenterOfRotation,
// ElementMin, ...) and unknown keys are skipped, as MetaIO skips them.
#include <algorithm>
#include <cctype>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "core/warn.hpp"
#include "io/volume_io.hpp"

namespace clrender {
namespace {

// The header must end (its ElementDataFile line) within this many bytes.
constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

struct ElementTypeName {
  const char* name;
  SampleType type;
};
// MetaIO's names and sizes (metaTypes.h: MET_LONG is 32 bits).
constexpr ElementTypeName kElementTypes[] = {
    {"MET_CHAR", SampleType::Int8},       {"MET_UCHAR", SampleType::UInt8},
    {"MET_SHORT", SampleType::Int16},     {"MET_USHORT", SampleType::UInt16},
    {"MET_INT", SampleType::Int32},       {"MET_UINT", SampleType::UInt32},
    {"MET_LONG", SampleType::Int32},      {"MET_ULONG", SampleType::UInt32},
    {"MET_LONG_LONG", SampleType::Int64}, {"MET_ULONG_LONG", SampleType::UInt64},
    {"MET_FLOAT", SampleType::Float32},   {"MET_DOUBLE", SampleType::Float64},
};

// What the reader takes from the header.
struct Header {
  int ndims = 0;
  std::uint64_t dims[3] = {0, 0, 0};
  std::optional<SampleType> type;
  std::string type_name;
  double spacing[3] = {1.0, 1.0, 1.0};
  double offset[3] = {0.0, 0.0, 0.0};
  double matrix[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row a: axis a's direction
  ByteOrder order = io::native_is_big_endian() ? ByteOrder::Big : ByteOrder::Little;
  bool binary = true;
  bool compressed = false;
  std::uint64_t compressed_size = 0;  // 0: unknown (to the end of the file)
  std::int64_t header_size = 0;       // > 0: skip; -1: the data ends the file
  std::string data_file;
  std::uint64_t local_offset = 0;  // LOCAL: where the data starts in the file
};

class Parser {
 public:
  Parser(const std::string& path, Log* log) : path_(path), log_(log) {}

  Header parse(const std::string& head) {
    std::size_t start = 0;
    int number = 0;
    while (start < head.size()) {
      std::size_t end = head.find('\n', start);
      if (end == std::string::npos) {
        fail_header("no ElementDataFile line" + std::string(head.size() >= kMaxHeaderBytes
                                                                ? " in the first 64 KiB"
                                                                : " (it ends the header)"));
      }
      line_ = ++number;
      std::string line = head.substr(start, end - start);
      start = end + 1;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (io::trim(line).empty()) continue;
      for (char c : line) {
        if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f) {
          fail_line("holds a control character (not a text header line)");
        }
      }
      const std::size_t eq = line.find('=');
      if (eq == std::string::npos) fail_line("'" + shorten(line) + "' is not KEY = VALUE");
      const std::string key = io::trim(line.substr(0, eq));
      const std::string value = io::trim(line.substr(eq + 1));
      check_key(key);
      if (!seen_.insert({key, line_}).second) {
        fail_line(key + " appears twice (also line " + std::to_string(seen_[key]) + ")");
      }
      if (key == "ElementDataFile") {
        h_.data_file = value;
        h_.local_offset = start;
        finish();
        return h_;
      }
      field(key, value);
    }
    fail_header("no ElementDataFile line (it ends the header)");
  }

 private:
  [[noreturn]] void fail_header(const std::string& why) const {
    io::fail(path_, "not a readable MetaImage header: " + why);
  }
  [[noreturn]] void fail_line(const std::string& why) const {
    fail_header("line " + std::to_string(line_) + ": " + why);
  }

  static std::string shorten(const std::string& s) {
    std::string out = s.size() > 40 ? s.substr(0, 40) + "..." : s;
    for (char& c : out) {
      if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
    }
    return out;
  }

  void check_key(const std::string& key) const {
    const bool name = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
    });
    if (!name) fail_line("key '" + shorten(key) + "' is not a name (letters, digits, _ . -)");
  }

  std::vector<std::string> words(const std::string& value) const {
    std::istringstream in(value);
    std::vector<std::string> out;
    for (std::string w; in >> w;) out.push_back(w);
    return out;
  }

  double number(const std::string& key, const std::string& word) const {
    const char* text = word.c_str();
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end == text || *end != '\0' || !std::isfinite(v)) {
      fail_line(key + ": '" + shorten(word) + "' is not a finite number");
    }
    return v;
  }

  std::int64_t integer(const std::string& key, const std::string& word) const {
    const char* text = word.c_str();
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE) {
      fail_line(key + ": '" + shorten(word) + "' is not an integer");
    }
    return v;
  }

  // `count` numbers, exactly; NDims must be known for the fields sized by it.
  std::vector<double> numbers(const std::string& key, const std::string& value, int count) const {
    const std::vector<std::string> w = words(value);
    if (int(w.size()) != count) {
      fail_line(key + " has " + std::to_string(w.size()) + " values (need " +
                std::to_string(count) + ")");
    }
    std::vector<double> out;
    for (const std::string& x : w) out.push_back(number(key, x));
    return out;
  }

  int ndims_for(const std::string& key) const {
    if (h_.ndims == 0) fail_line(key + " before NDims");
    return h_.ndims;
  }

  bool boolean(const std::string& key, const std::string& value) const {
    const std::string v = io::lower(value);
    if (v == "true" || v == "1") return true;
    if (v == "false" || v == "0") return false;
    fail_line(key + " is '" + shorten(value) + "' (True or False)");
  }

  void field(const std::string& key, const std::string& value) {
    if (key == "NDims") {
      const std::vector<std::string> w = words(value);
      if (w.size() != 1) fail_line("NDims has " + std::to_string(w.size()) + " values (need 1)");
      const char* text = w[0].c_str();
      char* end = nullptr;
      const double n = std::strtod(text, &end);
      if (end == text || *end != '\0') fail_line("NDims: '" + shorten(w[0]) + "' is not a number");
      if (n != 3.0) io::fail(path_, "NDims is " + shorten(w[0]) + " (need a 3-D volume)");
      h_.ndims = 3;
    } else if (key == "DimSize") {
      const std::vector<std::string> w = words(value);
      const int n = ndims_for(key);
      if (int(w.size()) != n) {
        fail_line("DimSize has " + std::to_string(w.size()) + " values (need " + std::to_string(n) +
                  ")");
      }
      for (int a = 0; a < n; ++a) {
        const std::int64_t d = integer(key, w[std::size_t(a)]);
        h_.dims[a] = d < 0 ? 0 : std::uint64_t(d);  // check_volume_size names it
      }
    } else if (key == "ElementType") {
      for (const ElementTypeName& t : kElementTypes) {
        if (value == t.name) h_.type = t.type;
      }
      h_.type_name = value;
      if (!h_.type) {
        io::fail(path_, "ElementType " + shorten(value) + " is not supported (need a scalar type)");
      }
    } else if (key == "ElementSpacing" || key == "ElementSize") {
      const std::vector<double> v = numbers(key, value, ndims_for(key));
      // ElementSize is the spacing only without ElementSpacing (MetaIO).
      if (key == "ElementSpacing" || !seen_.count("ElementSpacing")) {
        std::copy(v.begin(), v.end(), h_.spacing);
        spacing_from_ = key;
      }
    } else if (key == "Offset" || key == "Origin" || key == "Position" || key == "ImagePosition") {
      const std::vector<double> v = numbers(key, value, ndims_for(key));
      if (!offset_from_.empty()) {
        fail_line(key + " and " + offset_from_ + " both give the origin");
      }
      offset_from_ = key;
      std::copy(v.begin(), v.end(), h_.offset);
    } else if (key == "TransformMatrix" || key == "Rotation" || key == "Orientation") {
      const int n = ndims_for(key);
      const std::vector<double> v = numbers(key, value, n * n);
      if (!matrix_from_.empty()) {
        fail_line(key + " and " + matrix_from_ + " both give the orientation");
      }
      matrix_from_ = key;
      std::copy(v.begin(), v.end(), h_.matrix);
    } else if (key == "ElementByteOrderMSB" || key == "BinaryDataByteOrderMSB") {
      const bool msb = boolean(key, value);
      const std::string other =
          key == "ElementByteOrderMSB" ? "BinaryDataByteOrderMSB" : "ElementByteOrderMSB";
      if (seen_.count(other) && msb != (h_.order == ByteOrder::Big)) {
        fail_line(key + " contradicts " + other);
      }
      h_.order = msb ? ByteOrder::Big : ByteOrder::Little;
    } else if (key == "BinaryData") {
      h_.binary = boolean(key, value);
    } else if (key == "CompressedData") {
      h_.compressed = boolean(key, value);
    } else if (key == "CompressedDataSize") {
      const std::vector<std::string> w = words(value);
      if (w.size() != 1)
        fail_line("CompressedDataSize has " + std::to_string(w.size()) + " values");
      const std::int64_t n = integer(key, w[0]);
      if (n < 0) io::fail(path_, "CompressedDataSize is " + w[0] + " (must be >= 0)");
      h_.compressed_size = std::uint64_t(n);
    } else if (key == "HeaderSize") {
      const std::vector<std::string> w = words(value);
      if (w.size() != 1) fail_line("HeaderSize has " + std::to_string(w.size()) + " values");
      const std::int64_t n = integer(key, w[0]);
      if (n < -1) io::fail(path_, "HeaderSize is " + w[0] + " (bytes to skip, or -1)");
      h_.header_size = n;
    } else if (key == "ElementNumberOfChannels") {
      const std::vector<std::string> w = words(value);
      if (w.size() != 1) fail_line(key + " has " + std::to_string(w.size()) + " values");
      const std::int64_t n = integer(key, w[0]);
      if (n != 1) {
        io::fail(path_, "ElementNumberOfChannels is " + w[0] + " (need a scalar volume)");
      }
    } else if (key == "ObjectType") {
      if (value != "Image") io::fail(path_, "ObjectType is '" + shorten(value) + "' (need Image)");
    } else if (key == "AnatomicalOrientation") {
      // Informational: the TransformMatrix places the grid (as in ITK).
      const std::string v = value;
      const bool letters = v.size() == 3 && std::all_of(v.begin(), v.end(), [](char c) {
                             return std::strchr("RLAPSI?", c) != nullptr && c != '\0';
                           });
      if (!letters) {
        detail::warn(log_, path_,
                     "AnatomicalOrientation '" + shorten(v) +
                         "' is not three of R, L, A, P, S, I; ignored (TransformMatrix places "
                         "the grid)");
      }
    }
    // Everything else: nothing clrender uses.
  }

  void finish() {
    if (h_.ndims == 0) fail_header("no NDims");
    if (!seen_.count("DimSize")) fail_header("no DimSize");
    if (!h_.type) fail_header("no ElementType");
    if (h_.compressed && !h_.binary) {
      fail_header("CompressedData with BinaryData False (compressed data is binary)");
    }
  }

  const std::string& path_;
  Log* log_;
  Header h_;
  int line_ = 0;
  std::map<std::string, int> seen_;  // key -> its line
  std::string spacing_from_, offset_from_, matrix_from_;
};

// The first kMaxHeaderBytes of the file: all of any real header.
std::string file_head(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(kMaxHeaderBytes, '\0');
  in.read(&head[0], std::streamsize(head.size()));
  head.resize(std::size_t(in.gcount()));
  return head;
}

// A slice pattern, "ElementDataFile = slice%03d.raw [MIN [MAX STEP]]", names
// one file per z slice: slice numbers MIN (1), MIN + STEP (1), ... up to
// MAX (MIN + DimSize z - 1). The pattern holds exactly one integer
// conversion (%d, %i, %u, with a width and 0 flag: %03d) and %% for a
// percent sign.
struct SlicePattern {
  std::string prefix, suffix;
  int width = 0;
  bool zero_pad = false;
  bool is_unsigned = false;
  std::int64_t min = 1, max = 0, step = 1;

  std::string name(std::int64_t n) const {
    std::string digits = is_unsigned ? std::to_string(std::uint32_t(n)) : std::to_string(n);
    const bool negative = !digits.empty() && digits[0] == '-';
    if (negative) digits.erase(0, 1);
    const std::size_t used = digits.size() + (negative ? 1 : 0);
    if (int(used) < width) {
      const std::size_t pad = std::size_t(width) - used;
      digits = zero_pad ? std::string(pad, '0') + digits : digits;
      if (!zero_pad)
        return prefix + std::string(pad, ' ') + (negative ? "-" : "") + digits + suffix;
    }
    return prefix + (negative ? "-" : "") + digits + suffix;
  }
};

SlicePattern parse_slice_pattern(const std::string& path, const std::string& file,
                                 std::uint64_t slices) {
  std::istringstream in(file);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  const auto fail_pattern = [&](const std::string& why) {
    io::fail(path, "ElementDataFile '" + file + "': " + why +
                       " (a slice pattern takes PATTERN [MIN MAX STEP], integers, STEP not 0)");
  };
  SlicePattern p;
  const std::string& pattern = words.at(0);
  int conversions = 0;
  std::string* out = &p.prefix;
  for (std::size_t c = 0; c < pattern.size(); ++c) {
    if (pattern[c] != '%') {
      *out += pattern[c];
      continue;
    }
    if (c + 1 < pattern.size() && pattern[c + 1] == '%') {
      *out += '%';
      ++c;
      continue;
    }
    std::size_t e = c + 1;
    while (e < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[e]))) ++e;
    if (e == pattern.size() || std::string("diu").find(pattern[e]) == std::string::npos ||
        e - c > 4) {
      fail_pattern("the pattern holds a conversion other than %d, %0Nd, %i or %u");
    }
    const std::string flags = pattern.substr(c + 1, e - c - 1);
    p.zero_pad = !flags.empty() && flags[0] == '0';
    p.width = flags.empty() ? 0 : std::atoi(flags.c_str());
    p.is_unsigned = pattern[e] == 'u';
    ++conversions;
    out = &p.suffix;
    c = e;
  }
  if (conversions != 1) fail_pattern("the pattern must number the slices exactly once");
  if (words.size() == 3 || words.size() > 4) {
    fail_pattern(std::to_string(words.size() - 1) + " words after the pattern");
  }
  std::int64_t v[4] = {0, 0, 0, 0};
  for (std::size_t k = 1; k < words.size(); ++k) {
    char* end = nullptr;
    errno = 0;
    v[k] = std::strtoll(words[k].c_str(), &end, 10);
    if (*end != '\0' || end == words[k].c_str() || errno == ERANGE ||
        std::llabs(v[k]) > (std::int64_t(1) << 31)) {
      fail_pattern("'" + words[k] + "' is not an integer");
    }
  }
  if (words.size() >= 2) p.min = v[1];
  p.max = p.min + std::int64_t(slices) - 1;
  if (words.size() == 4) {
    p.max = v[2];
    p.step = v[3];
    if (p.step == 0) fail_pattern("STEP is 0");
    if (p.step < 0) fail_pattern("STEP is negative");
    const std::int64_t named = p.max < p.min ? 0 : 1 + (p.max - p.min) / p.step;
    if (std::uint64_t(named) < slices) {
      fail_pattern("MIN MAX STEP name " + std::to_string(named) + " slices where DimSize has " +
                   std::to_string(slices));
    }
    p.max = p.min + (std::int64_t(slices) - 1) * p.step;  // the first DimSize z of them
  }
  return p;
}

// `shown` is the file's name as the header gives it.
std::uint64_t file_size(const std::string& path, const std::string& file,
                        const std::string& shown) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    io::fail(path, "cannot read data: ElementDataFile '" + shown + "' is not a readable file");
  }
  const std::uint64_t size = fs::file_size(file, ec);
  if (ec) io::fail(path, "cannot read data '" + shown + "': " + ec.message());
  return size;
}

// ASCII data (BinaryData = False): `count` numbers separated by white space,
// each cast to the element type, as MetaIO does.
template <typename T>
void parse_ascii_as(const std::string& path, const std::string& text, std::size_t count,
                    std::vector<std::byte>& out) {
  out.resize(count * sizeof(T));
  const char* p = text.c_str();
  for (std::size_t i = 0; i < count; ++i) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p || !std::isfinite(v)) {
      io::fail(path, "cannot read ASCII data: value " + std::to_string(i) + " of " +
                         std::to_string(count) + " is missing or not a finite number");
    }
    p = end;
    if (std::is_integral_v<T> && !(v > double(std::numeric_limits<T>::lowest()) - 1.0 &&
                                   v < double(std::numeric_limits<T>::max()) + 1.0)) {
      std::ostringstream m;
      m << "cannot read ASCII data: value " << i << " is " << v
        << ", outside the element type's range";
      io::fail(path, m.str());
    }
    const T t = T(v);  // integers truncate toward zero, as MetaIO's cast does
    std::memcpy(out.data() + i * sizeof(T), &t, sizeof(T));
  }
}

std::vector<std::byte> parse_ascii(const std::string& path, const std::string& text,
                                   std::size_t count, SampleType type) {
  std::vector<std::byte> out;
  switch (type) {
    case SampleType::Int8:
      parse_ascii_as<std::int8_t>(path, text, count, out);
      break;
    case SampleType::UInt8:
      parse_ascii_as<std::uint8_t>(path, text, count, out);
      break;
    case SampleType::Int16:
      parse_ascii_as<std::int16_t>(path, text, count, out);
      break;
    case SampleType::UInt16:
      parse_ascii_as<std::uint16_t>(path, text, count, out);
      break;
    case SampleType::Int32:
      parse_ascii_as<std::int32_t>(path, text, count, out);
      break;
    case SampleType::UInt32:
      parse_ascii_as<std::uint32_t>(path, text, count, out);
      break;
    case SampleType::Int64:
      parse_ascii_as<std::int64_t>(path, text, count, out);
      break;
    case SampleType::UInt64:
      parse_ascii_as<std::uint64_t>(path, text, count, out);
      break;
    case SampleType::Float32:
      parse_ascii_as<float>(path, text, count, out);
      break;
    case SampleType::Float64:
      parse_ascii_as<double>(path, text, count, out);
      break;
  }
  return out;
}

// The bytes of one data file (the .mha itself for LOCAL, from `start`;
// `shown`: its name in the header): `bytes` raw bytes in file order, sizes
// checked before anything is read.
std::vector<std::byte> read_data_file(const std::string& path, const Header& h,
                                      const std::string& file, const std::string& shown,
                                      std::uint64_t start, std::size_t count, std::uint64_t bytes) {
  const std::uint64_t size = file_size(path, file, shown);
  const std::string which = file == path ? "" : " '" + shown + "'";
  std::uint64_t offset = start;
  if (h.header_size > 0) offset = std::uint64_t(h.header_size);
  if (h.header_size == -1 && !h.compressed && h.binary) offset = size >= bytes ? size - bytes : 0;
  const std::uint64_t have = size > offset ? size - offset : 0;
  if (!h.binary) {
    if (have > (std::uint64_t(1) << 34)) io::fail(path, "ASCII data over 16 GiB");
    const std::vector<std::byte> text = io::read_bytes(path, file, offset, have);
    return parse_ascii(path, std::string(reinterpret_cast<const char*>(text.data()), text.size()),
                       count, *h.type);
  }
  if (h.compressed) {
    const std::uint64_t stored = h.compressed_size ? h.compressed_size : have;
    if (have < stored) {
      std::ostringstream m;
      m << "cannot read data" << which << ": truncated, " << have
        << " bytes where CompressedDataSize is " << stored;
      io::fail(path, m.str());
    }
    return io::inflate_bytes(path, io::read_bytes(path, file, offset, stored), bytes);
  }
  if (have < bytes) {
    std::ostringstream m;
    m << "cannot read data" << which << ": truncated, " << have << " bytes where the header needs "
      << bytes;
    io::fail(path, m.str());
  }
  return io::read_bytes(path, file, offset, bytes);
}

}  // namespace

Volume read_metaimage(const std::string& path, const ReadOptions& options) {
  namespace fs = std::filesystem;
  io::check_readable_file(path);
  const Header h = Parser(path, options.log).parse(file_head(path));
  const SampleType type = *h.type;
  io::check_volume_size(path, h.dims, io::sample_size(type), voxel_size(io::stored_type(type)),
                        h.type_name);
  io::GridPlacement placement;
  for (int a = 0; a < 3; ++a) {
    const double s = h.spacing[a];
    if (!(std::isfinite(s) && s > 0.0)) {
      std::ostringstream m;
      m << "ElementSpacing " << a << " is " << s << " (must be finite and > 0)";
      io::fail(path, m.str());
    }
    for (int c = 0; c < 3; ++c) placement.axes[a][c] = s * h.matrix[a * 3 + c];
    placement.origin[a] = h.offset[a];
  }

  const std::string& file = h.data_file;
  if (file.empty()) {
    io::fail(path, "ElementDataFile is missing (it names the data file, or LOCAL)");
  }
  if (file.rfind("LIST", 0) == 0) {
    io::fail(path,
             "ElementDataFile LIST (slice files listed below the header) is not supported; "
             "use one data file or a slice pattern");
  }
  const std::size_t count = std::size_t(h.dims[0] * h.dims[1] * h.dims[2]);
  const std::size_t es = io::sample_size(type);
  const auto beside = [&](const std::string& name) {
    fs::path p = name;
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    return p.string();
  };
  std::vector<std::byte> raw;
  if (file == "LOCAL" || file == "Local" || file == "local") {
    raw = read_data_file(path, h, path, path, h.local_offset, count, std::uint64_t(count) * es);
  } else if (file.find('%') != std::string::npos) {
    const SlicePattern pattern = parse_slice_pattern(path, file, h.dims[2]);
    const std::size_t per_slice = std::size_t(h.dims[0] * h.dims[1]);
    raw.reserve(count * es);
    for (std::int64_t n = pattern.min; n <= pattern.max; n += pattern.step) {
      const std::string name = pattern.name(n);
      const std::vector<std::byte> slice =
          read_data_file(path, h, beside(name), name, 0, per_slice, per_slice * es);
      raw.insert(raw.end(), slice.begin(), slice.end());
    }
  } else {
    raw = read_data_file(path, h, beside(file), file, 0, count, std::uint64_t(count) * es);
  }
  // ASCII values are parsed in native order already.
  const ByteOrder order =
      h.binary ? h.order : (io::native_is_big_endian() ? ByteOrder::Big : ByteOrder::Little);
  std::vector<std::byte> data = io::decode_samples(std::move(raw), count, type, order);
  const glm::ivec3 grid{int(h.dims[0]), int(h.dims[1]), int(h.dims[2])};
  return io::place_volume(path, "TransformMatrix", grid, placement, io::stored_type(type),
                          std::move(data), options.log);
}

}  // namespace clrender
