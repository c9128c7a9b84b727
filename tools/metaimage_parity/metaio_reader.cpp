// The MetaImage reader before clrender parsed MetaImage itself (kept only
// for tools/metaimage_parity): MetaImage volumes (.mhd + data file, .mha) through ITK's MetaIO library,
// which handles the header, detached, slice-pattern and compressed data and byte
// order; this reader checks what it gets before anything large is read.
#include <metaImage.h>

#include <algorithm>
#include <cctype>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <vector>

#include "io/volume_io.hpp"

namespace clrender {
namespace {

// MetaIO (ITK 5.2) reports short data, missing or short slice files and
// corrupt compressed data only as a note on std::cerr: Read() still returns
// true (tried by hand for each; MetaImage.RefusesTruncatedAndCorruptData in
// tests/unit/test_volume_formats.cpp needs the note for corrupt zlib data).
// Doing without that note would mean decoding the data here instead of in
// MetaIO, so the reader captures std::cerr while MetaIO reads, and fails the
// read when anything was written. std::cerr is process-wide, so:
// - every MetaIO call is serialised by this mutex, and std::cerr is
//   redirected only under it, around MetaIO's Read calls (CaptureCerr);
// - the library itself never writes to std::cerr (warnings go to a Log,
//   include/clrender/log.hpp), so nothing of ours, from this thread or
//   another, lands in the capture. What remains is a program that writes to
//   std::cerr itself on another thread while a MetaImage read runs; that is
//   documented in io.hpp (read_metaimage).
std::mutex& metaio_mutex() {
  static std::mutex m;
  return m;
}

// Collects what MetaIO prints to std::cerr while it works, so the error can
// quote it in one line instead of spilling several onto the terminal. Only
// under metaio_mutex().
class CaptureCerr {
 public:
  CaptureCerr() : saved_(std::cerr.rdbuf(text_.rdbuf())) {}
  ~CaptureCerr() { std::cerr.rdbuf(saved_); }
  CaptureCerr(const CaptureCerr&) = delete;
  CaptureCerr& operator=(const CaptureCerr&) = delete;

  bool empty() const { return text_.str().find_first_not_of(" \t\r\n") == std::string::npos; }

  // MetaIO's last non-empty line, without its "MetaImage: M_Read: " prefixes.
  std::string last_line() const {
    std::istringstream lines(text_.str());
    std::string best;
    for (std::string line; std::getline(lines, line);) {
      for (char& c : line) {
        if (static_cast<unsigned char>(c) < 0x20) c = ' ';
      }
      if (line.find_first_not_of(' ') != std::string::npos) best = line;
    }
    for (std::size_t colon;
         (colon = best.find(": ")) != std::string::npos && best.compare(0, 4, "Meta") == 0;) {
      best = best.substr(colon + 2);
    }
    return best.empty() ? "MetaIO gives no reason" : best;
  }

 private:
  std::ostringstream text_;
  std::streambuf* saved_;
};

bool sample_type_for(MET_ValueEnumType met, SampleType* out) {
  int size = 0;
  if (!MET_SizeOfType(met, &size)) return false;
  switch (met) {
    case MET_CHAR:
    case MET_SHORT:
    case MET_INT:
    case MET_LONG:
    case MET_LONG_LONG:
      *out = size == 1   ? SampleType::Int8
             : size == 2 ? SampleType::Int16
             : size == 4 ? SampleType::Int32
                         : SampleType::Int64;
      return size == 1 || size == 2 || size == 4 || size == 8;
    case MET_UCHAR:
    case MET_USHORT:
    case MET_UINT:
    case MET_ULONG:
    case MET_ULONG_LONG:
      *out = size == 1   ? SampleType::UInt8
             : size == 2 ? SampleType::UInt16
             : size == 4 ? SampleType::UInt32
                         : SampleType::UInt64;
      return size == 1 || size == 2 || size == 4 || size == 8;
    case MET_FLOAT:
      *out = SampleType::Float32;
      return size == 4;
    case MET_DOUBLE:
      *out = SampleType::Float64;
      return size == 8;
    default:
      return false;
  }
}

std::string met_type_name(MET_ValueEnumType met) {
  char name[80] = "";
  if (MET_TypeToString(met, name)) return name;
  return "unknown";
}

// The first 64 KiB of the file: all of any real header.
std::string file_head(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(64 * 1024, '\0');
  in.read(&head[0], std::streamsize(head.size()));
  head.resize(std::size_t(in.gcount()));
  return head;
}

// What MetaIO trusts in the header lines, checked before it sees the file.
// Lines are split as MetaIO's MET_Read splits them: the key is the text up
// to the first '=' or ':' (blanks trimmed), the value follows the run of
// '=', ':' and blanks after it ("NDims:= 5" is NDims 5 to MetaIO).
// - MetaIO copies each key, and string values such as ElementDataFile, into
//   255-byte buffers with strcpy, so longer ones overflow them (glibc
//   aborted the process on a key; a long value corrupted the heap without
//   a word); keys (or a whole line without a separator) and values are
//   limited to 200 characters;
// - it reads NDims values for DimSize, ElementSpacing and the like without
//   bounding NDims, so NDims = 2147483647 (or -5) keeps it reading for
//   minutes. Every NDims line (MetaIO reads each one) must be 1..16. Its
//   number is read as MetaIO reads it, past blanks and line ends (an NDims
//   whose value is on the next line counts); anything that is not a number
//   is left for MetaIO to refuse.
void check_header_lines(const std::string& path, const std::string& head) {
  static const char* const kSeparators = "=:";
  std::size_t start = 0;
  while (start < head.size()) {
    std::size_t end = head.find('\n', start);
    if (end == std::string::npos) end = head.size();
    const std::string line = head.substr(start, end - start);
    const std::size_t line_start = start;
    start = end + 1;
    const std::size_t sep = line.find_first_of(kSeparators);
    const std::string key = io::trim(line.substr(0, sep));
    const std::size_t value_at =
        sep == std::string::npos ? std::string::npos : line.find_first_not_of(kSeparators, sep);
    const std::string value = value_at == std::string::npos ? "" : io::trim(line.substr(value_at));
    if (key.size() > 200 || value.size() > 200) {
      io::fail(path, "a header " + std::string(key.size() > 200 ? "key" : "value") + " of " +
                         std::to_string(std::max(key.size(), value.size())) +
                         " characters (at most 200)");
    }
    if (sep == std::string::npos) continue;
    if (key == "ElementDataFile") return;  // data follows
    if (key != "NDims") continue;
    // MetaIO skips separators and white space, then reads a number.
    const std::size_t number_at = head.find_first_not_of("=: \t\r\n\v\f", line_start + sep);
    if (number_at == std::string::npos) continue;
    const char* text = head.c_str() + number_at;
    char* stop = nullptr;
    const double n = std::strtod(text, &stop);
    if (stop == text) continue;
    if (!(n >= 1.0 && n <= 16.0)) {
      // The number as written (what strtod read), at most 40 characters.
      const std::size_t length = std::size_t(stop - text);
      io::fail(path, "NDims is " + std::string(text, std::min<std::size_t>(length, 40)) +
                         (length > 40 ? "..." : "") + " (need a 3-D volume)");
    }
  }
}

// A slice pattern, "ElementDataFile = slice%03d.raw [MIN MAX STEP]", names
// one file per slice. MetaIO takes the step from the last word and divides
// by it, so with MIN and MAX but no STEP, a STEP of 0 or more words than
// these it can die of a division by zero. Only the pattern alone, with MIN,
// or with MIN MAX STEP as integers and a non-zero STEP reach MetaIO.
// MetaIO also hands the pattern to sprintf with the slice number, so it
// must hold exactly one integer conversion (%d, %03d, %i, %u) and no other
// (%% is a literal percent sign).
void check_slice_pattern(const std::string& path, const std::string& file) {
  if (file.find('%') == std::string::npos) return;
  std::istringstream in(file);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  const auto fail_pattern = [&](const std::string& why) {
    io::fail(path, "ElementDataFile '" + file + "': " + why +
                       " (a slice pattern takes PATTERN [MIN MAX STEP], integers, STEP not 0)");
  };
  int conversions = 0;
  const std::string& pattern = words.at(0);
  for (std::size_t c = 0; c < pattern.size(); ++c) {
    if (pattern[c] != '%') continue;
    if (c + 1 < pattern.size() && pattern[c + 1] == '%') {
      ++c;
      continue;
    }
    std::size_t e = c + 1;
    while (e < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[e]))) ++e;
    if (e == pattern.size() || std::string("diu").find(pattern[e]) == std::string::npos ||
        e - c > 4) {
      fail_pattern("the pattern holds a conversion other than %d, %0Nd, %i or %u");
    }
    ++conversions;
    c = e;
  }
  if (conversions != 1) fail_pattern("the pattern must number the slices exactly once");
  if (words.size() == 3 || words.size() > 4) {
    fail_pattern(std::to_string(words.size() - 1) + " words after the pattern");
  }
  for (std::size_t k = 1; k < words.size(); ++k) {
    char* end = nullptr;
    const long v = std::strtol(words[k].c_str(), &end, 10);
    if (*end != '\0' || end == words[k].c_str())
      fail_pattern("'" + words[k] + "' is not an integer");
    if (k == 3 && v == 0) fail_pattern("STEP is 0");
  }
}

// The ElementDataFile forms MetaIO would fail on: none, LIST (its list
// reader crashes on malformed lists, found by fuzzing), or a slice pattern
// it would misuse.
void check_data_file_name(const std::string& path, const std::string& file) {
  if (file.empty()) {
    io::fail(path, "ElementDataFile is missing (it names the data file, or LOCAL)");
  }
  if (file.rfind("LIST", 0) == 0) {
    io::fail(path,
             "ElementDataFile LIST (slice files listed below the header) is not supported; "
             "use one data file or a slice pattern");
  }
  check_slice_pattern(path, file);
}

// MetaIO's header, with the one field it keeps to itself.
class MetaHeader : public MetaImage {
 public:
  std::int64_t compressed_data_size() const { return std::int64_t(m_CompressedDataSize); }
};

// MetaIO trusts the header's sizes: it reads short or missing uncompressed
// data with only a note on stderr, and allocates whatever CompressedDataSize
// says before reading it. So the bytes are counted here first: LOCAL data
// follows the ElementDataFile line, a detached file holds HeaderSize bytes
// and then the data (slice patterns are left to MetaIO). `need` is
// the uncompressed size; compressed data must hold CompressedDataSize bytes
// where the header gives one (without it MetaIO reads to the end). `head` is
// file_head(path).
void check_data_size(const std::string& path, const std::string& head, const MetaHeader& header,
                     std::uint64_t need) {
  namespace fs = std::filesystem;
  const std::string file = header.ElementDataFileName();
  const std::int64_t compressed = header.CompressedData() ? header.compressed_data_size() : 0;
  if (compressed < 0) {
    io::fail(path, "CompressedDataSize is " + std::to_string(compressed) + " (must be >= 0)");
  }
  if (header.CompressedData() && compressed == 0) return;
  std::error_code ec;
  std::uint64_t have = 0;
  if (file == "LOCAL") {
    const std::size_t key = head.find("ElementDataFile");
    const std::size_t eol = key == std::string::npos ? key : head.find('\n', key);
    if (eol == std::string::npos) return;
    const std::uint64_t size = fs::file_size(path, ec);
    have = size > eol + 1 ? size - (eol + 1) : 0;
  } else if (file.find('%') == std::string::npos) {
    fs::path data = file;
    if (data.is_relative()) data = fs::path(path).parent_path() / data;
    if (!fs::is_regular_file(data, ec)) {
      io::fail(path, "cannot read data: ElementDataFile '" + file + "' is not a readable file");
    }
    const std::uint64_t size = fs::file_size(data, ec);
    const std::uint64_t skip = header.HeaderSize() > 0 ? std::uint64_t(header.HeaderSize()) : 0;
    have = size > skip ? size - skip : 0;
  } else {
    return;
  }
  if (header.CompressedData()) need = std::uint64_t(compressed);
  if (!ec && have < need) {
    std::ostringstream m;
    m << "cannot read data: truncated, " << have << " bytes where "
      << (header.CompressedData() ? "CompressedDataSize is " : "the header needs ") << need;
    io::fail(path, m.str());
  }
}

}  // namespace

Volume read_metaimage_metaio(const std::string& path, const ReadOptions& options) {
  io::check_readable_file(path);
  const std::string head = file_head(path);
  check_header_lines(path, head);
  std::unique_lock<std::mutex> lock(metaio_mutex());

  // Pass 1: the header only, so sizes are checked before anything is allocated.
  MetaHeader header;
  {
    const CaptureCerr capture;
    if (!header.Read(path.c_str(), false)) {
      io::fail(path, "not a readable MetaImage header: " + capture.last_line());
    }
  }
  if (header.NDims() != 3) {
    io::fail(path, "NDims is " + std::to_string(header.NDims()) + " (need a 3-D volume)");
  }
  if (header.ElementNumberOfChannels() != 1) {
    io::fail(path, "ElementNumberOfChannels is " +
                       std::to_string(header.ElementNumberOfChannels()) +
                       " (need a scalar volume)");
  }
  SampleType type;
  if (!sample_type_for(header.ElementType(), &type)) {
    io::fail(path, "ElementType " + met_type_name(header.ElementType()) +
                       " is not supported (need a scalar type)");
  }
  std::uint64_t dims[3];
  for (int a = 0; a < 3; ++a) dims[a] = std::uint64_t(std::max(header.DimSize(a), 0));
  io::check_volume_size(path, dims, io::sample_size(type), voxel_size(io::stored_type(type)),
                        met_type_name(header.ElementType()));
  io::GridPlacement placement;
  const double* matrix = header.TransformMatrix();
  for (int a = 0; a < 3; ++a) {
    const double s = header.ElementSpacing(a);
    if (!(std::isfinite(s) && s > 0.0)) {
      std::ostringstream m;
      m << "ElementSpacing " << a << " is " << s << " (must be finite and > 0)";
      io::fail(path, m.str());
    }
    // MetaIO stores axis a's direction as row a of TransformMatrix.
    for (int c = 0; c < 3; ++c) placement.axes[a][c] = s * matrix[a * 3 + c];
    placement.origin[a] = header.Offset(a);
  }

  check_data_file_name(path, header.ElementDataFileName());
  check_data_size(path, head, header, dims[0] * dims[1] * dims[2] * io::sample_size(type));

  // Pass 2: the data; MetaIO decompresses. It notes short or corrupt data on
  // stderr only, so anything it says now is an error.
  MetaImage image;
  {
    const CaptureCerr capture;
    if (!image.Read(path.c_str(), true) || !image.ElementData() || !capture.empty()) {
      io::fail(path, std::string("cannot read ") + (header.CompressedData() ? "compressed " : "") +
                         "data: " + capture.last_line());
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (std::uint64_t(image.DimSize(a)) != dims[a] || image.ElementType() != header.ElementType()) {
      io::fail(path, "cannot read data: file changed while reading");
    }
  }
  const std::size_t count = dims[0] * dims[1] * dims[2];
  image.ElementByteOrderFix();  // to native byte order
  std::vector<std::byte> data = io::convert_samples(image.ElementData(), count, type);
  image.Clear();
  lock.unlock();
  const glm::ivec3 grid{int(dims[0]), int(dims[1]), int(dims[2])};
  return io::place_volume(path, "TransformMatrix", grid, placement, io::stored_type(type),
                          std::move(data), options.log);
}

}  // namespace clrender
