// Transfer functions from JSON (format: docs/transfer_function_format.md).
//
// The parser is deliberately strict: unknown keys, duplicate keys and wrong
// types are errors that name the file and the field, because a silently
// ignored typo ("colours", "tua") renders a plausible but wrong image.

#include "io/transfer_function_json.hpp"

#include "core/text.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

namespace clrender {
namespace {

using nlohmann::json;

// JSON library messages may span lines; ours are one line by contract.
using detail::one_line;

std::string format_number(double v) {
  std::ostringstream m;
  m << v;
  return m.str();
}

std::string join(std::initializer_list<const char*> names) {
  std::string out;
  for (const char* n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

// Everything the parser needs to word an error: the source prefix.
class Parser {
 public:
  explicit Parser(const std::string& source) : source_(source) {}

  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(source_ + ": " + message);
  }

  void check_keys(const json& object, std::initializer_list<const char*> allowed,
                  const std::string& where) const {
    for (auto it = object.begin(); it != object.end(); ++it) {
      const bool known =
          std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return it.key() == a; });
      if (!known) {
        fail("unknown key '" + it.key() + "' " + where + " (expected " + join(allowed) + ")");
      }
    }
  }

  const json& require(const json& object, const char* key, const std::string& where) const {
    auto it = object.find(key);
    if (it == object.end()) fail(where + " is missing '" + key + "'");
    return *it;
  }

  double number(const json& value, const std::string& field) const {
    if (!value.is_number()) fail(field + " must be a number");
    return value.get<double>();
  }

  // A colour: [r, g, b] or a string parse_color understands. Range checks on
  // the array form are left to TransferFunction so both forms report alike.
  glm::dvec3 color(const json& value, const std::string& field) const {
    if (value.is_string()) return parse_color(value.get<std::string>(), source_ + ": " + field);
    if (value.is_array() && value.size() == 3 &&
        std::all_of(value.begin(), value.end(), [](const json& v) { return v.is_number(); })) {
      return {value[0].get<double>(), value[1].get<double>(), value[2].get<double>()};
    }
    fail(field + " must be an array of 3 numbers or a \"#rrggbb\" string");
  }

  const std::string& source() const { return source_; }

 private:
  const std::string& source_;
};

std::vector<ColorPoint> parse_colors(const Parser& p, const json& colors) {
  if (!colors.is_array()) p.fail("colors must be an array of points");
  std::vector<ColorPoint> out;
  for (std::size_t i = 0; i < colors.size(); ++i) {
    const json& point = colors[i];
    const std::string where = "colors[" + std::to_string(i) + "]";
    if (point.is_object()) {
      p.check_keys(point, {"x", "rgb"}, "in " + where);
      const double x = p.number(p.require(point, "x", where), where + ".x");
      out.push_back({x, p.color(p.require(point, "rgb", where), where + ".rgb")});
    } else if (point.is_array() && point.size() == 4 &&
               std::all_of(point.begin(), point.end(),
                           [](const json& v) { return v.is_number(); })) {
      out.push_back({point[0].get<double>(),
                     {point[1].get<double>(), point[2].get<double>(), point[3].get<double>()}});
    } else if (point.is_array() && point.size() == 2 && point[0].is_number() &&
               point[1].is_string()) {
      out.push_back({point[0].get<double>(), p.color(point[1], where + "[1]")});
    } else {
      p.fail(where + " must be an object {\"x\": ..., \"rgb\": ...} or a row [x, r, g, b]");
    }
  }
  return out;
}

std::vector<AttenuationPoint> parse_attenuation(const Parser& p, const json& attenuation) {
  if (!attenuation.is_array()) p.fail("attenuation must be an array of points");
  std::vector<AttenuationPoint> out;
  for (std::size_t i = 0; i < attenuation.size(); ++i) {
    const json& point = attenuation[i];
    const std::string where = "attenuation[" + std::to_string(i) + "]";
    if (point.is_object()) {
      p.check_keys(point, {"x", "tau"}, "in " + where);
      const double x = p.number(p.require(point, "x", where), where + ".x");
      out.push_back({x, p.number(p.require(point, "tau", where), where + ".tau")});
    } else if (point.is_array() && point.size() == 2 && point[0].is_number() &&
               point[1].is_number()) {
      out.push_back({point[0].get<double>(), point[1].get<double>()});
    } else {
      p.fail(where + " must be an object {\"x\": ..., \"tau\": ...} or a row [x, tau]");
    }
  }
  return out;
}

std::vector<Isosurface> parse_isosurfaces(const Parser& p, const json& isosurfaces) {
  if (!isosurfaces.is_array()) p.fail("isosurfaces must be an array of objects");
  std::vector<Isosurface> out;
  for (std::size_t i = 0; i < isosurfaces.size(); ++i) {
    const json& s = isosurfaces[i];
    const std::string where = "isosurfaces[" + std::to_string(i) + "]";
    if (!s.is_object()) {
      p.fail(where + " must be an object {\"value\": ..., \"opacity\": ..., \"color\": ...}");
    }
    p.check_keys(s, {"value", "opacity", "color"}, "in " + where);
    Isosurface iso;
    iso.value = p.number(p.require(s, "value", where), where + ".value");
    iso.opacity = p.number(p.require(s, "opacity", where), where + ".opacity");
    // White by default: the surface then shows the lighting alone.
    auto c = s.find("color");
    iso.rgb = c == s.end() ? glm::dvec3(1.0) : p.color(*c, where + ".color");
    out.push_back(iso);
  }
  return out;
}

// Maps positions given in data units onto [0, 1] of the domain. Checked here,
// before mapping, so the message quotes the value the user actually wrote.
template <typename Point>
void map_data_positions(const Parser& p, std::vector<Point>& points, const char* field,
                        std::pair<double, double> domain) {
  const auto [lo, hi] = domain;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double x = points[i].x;
    if (!(x >= lo && x <= hi)) {
      p.fail(std::string(field) + "[" + std::to_string(i) + "].x = " + format_number(x) +
             " is outside the domain [" + format_number(lo) + ", " + format_number(hi) + "]");
    }
    // The clamp only absorbs rounding; x == hi already maps to exactly 1.
    points[i].x = std::clamp((x - lo) / (hi - lo), 0.0, 1.0);
  }
}

}  // namespace

glm::dvec3 parse_color(const std::string& text, const std::string& what) {
  auto bad = [&]() -> InputError {
    return InputError(what + ": '" + text +
                      "' is not a colour (use #rrggbb or r,g,b with values in [0, 1])");
  };
  if (!text.empty() && text[0] == '#') {
    if (text.size() != 7 || !std::all_of(text.begin() + 1, text.end(),
                                         [](unsigned char c) { return std::isxdigit(c) != 0; })) {
      throw bad();
    }
    glm::dvec3 rgb;
    for (int k = 0; k < 3; ++k) {
      rgb[k] = std::stoi(text.substr(1 + 2 * k, 2), nullptr, 16) / 255.0;
    }
    return rgb;
  }
  // "r,g,b": exactly three comma-separated numbers, spaces allowed around them.
  glm::dvec3 rgb;
  std::size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = text.find(',', start);
    if ((k < 2) != (comma != std::string::npos)) throw bad();
    const std::string part =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const char* begin = part.c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(begin, &end);
    if (end == begin || errno == ERANGE) throw bad();
    while (*end == ' ' || *end == '\t') ++end;
    // strtod accepts "nan", "inf" and hex floats; the range check drops the
    // first two, and nothing useful is lost by allowing the last.
    if (*end != '\0' || !(v >= 0.0 && v <= 1.0)) throw bad();
    rgb[k] = v;
    start = comma + 1;
  }
  return rgb;
}

nlohmann::json io::parse_strict_json(const std::string& json_text, const std::string& source) {
  const Parser p(source);
  if (std::all_of(json_text.begin(), json_text.end(),
                  [](unsigned char c) { return std::isspace(c) != 0; })) {
    p.fail("is empty (expected a JSON object)");
  }
  // nlohmann keeps the last of duplicate keys without a word; a callback that
  // tracks the keys of every open object turns that into an error.
  std::vector<std::set<std::string>> open_objects;
  auto callback = [&](int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        open_objects.emplace_back();
        break;
      case json::parse_event_t::object_end:
        if (!open_objects.empty()) open_objects.pop_back();
        break;
      case json::parse_event_t::key:
        if (!open_objects.empty() &&
            !open_objects.back().insert(parsed.get<std::string>()).second) {
          p.fail("duplicate key '" + parsed.get<std::string>() + "'");
        }
        break;
      default:
        break;
    }
    return true;
  };

  json doc;
  try {
    // Strict by default: trailing content after the document is an error.
    doc = json::parse(json_text, callback);
  } catch (const json::exception& e) {
    std::string message = e.what();
    // Drop the "[json.exception.parse_error.101] " tag; it means nothing to users.
    if (!message.empty() && message[0] == '[') {
      const std::size_t close = message.find("] ");
      if (close != std::string::npos) message.erase(0, close + 2);
    }
    p.fail("invalid JSON: " + one_line(message));
  }

  return doc;
}

TransferFunction parse_transfer_function(const std::string& json_text, const std::string& source,
                                         const std::string& preset_name) {
  const Parser p(source);
  const json doc = io::parse_strict_json(json_text, source);
  // ParaView presets are recognised by content: a list, or RGBPoints/Points.
  if (io::is_paraview_preset(doc)) return io::paraview_preset_from_json(doc, source, preset_name);
  if (!preset_name.empty()) {
    p.fail("is a clrender transfer function, not a list of ParaView presets; '#" + preset_name +
           "' does not apply");
  }
  if (!doc.is_object()) p.fail("the top level must be a JSON object");
  p.check_keys(doc, {"domain", "positions", "colors", "attenuation", "isosurfaces"},
               "at top level");

  std::optional<std::pair<double, double>> domain;
  if (auto d = doc.find("domain"); d != doc.end()) {
    if (!d->is_array() || d->size() != 2 || !(*d)[0].is_number() || !(*d)[1].is_number()) {
      p.fail("domain must be an array of 2 numbers [lo, hi]");
    }
    const double lo = (*d)[0].get<double>();
    const double hi = (*d)[1].get<double>();
    if (!(lo < hi)) {
      p.fail("domain [" + format_number(lo) + ", " + format_number(hi) + "] needs lo < hi");
    }
    domain = std::make_pair(lo, hi);
  }

  bool data_positions = false;
  if (auto pos = doc.find("positions"); pos != doc.end()) {
    if (!pos->is_string()) p.fail("positions must be the string \"normalized\" or \"data\"");
    const std::string mode = pos->get<std::string>();
    if (mode == "data") {
      data_positions = true;
    } else if (mode != "normalized") {
      p.fail("positions must be \"normalized\" or \"data\", not '" + mode + "'");
    }
  }
  if (data_positions && !domain) p.fail("positions is \"data\" but no domain [lo, hi] is given");

  auto colors_it = doc.find("colors");
  if (colors_it == doc.end()) p.fail("missing 'colors' (an array of colour points)");
  auto attenuation_it = doc.find("attenuation");
  if (attenuation_it == doc.end()) {
    p.fail("missing 'attenuation' (an array of attenuation points)");
  }
  std::vector<ColorPoint> colors = parse_colors(p, *colors_it);
  std::vector<AttenuationPoint> attenuation = parse_attenuation(p, *attenuation_it);
  std::vector<Isosurface> isosurfaces;
  if (auto s = doc.find("isosurfaces"); s != doc.end()) isosurfaces = parse_isosurfaces(p, *s);

  if (data_positions) {
    map_data_positions(p, colors, "colors", *domain);
    map_data_positions(p, attenuation, "attenuation", *domain);
  }
  // The constructor checks order, ranges and colours, naming `source`.
  return TransferFunction(std::move(colors), std::move(attenuation), std::move(isosurfaces), domain,
                          source);
}

TransferFunction read_transfer_function(const std::string& spec) {
  namespace fs = std::filesystem;
  if (spec.empty()) throw InputError("transfer function: empty file name");
  std::error_code ec;  // a failed status() reads as "not found" below
  // FILE.json#Name picks a preset from a ParaView list (a file of that very
  // name, '#' included, wins).
  std::string path = spec, preset_name;
  if (const auto hash = spec.rfind('#');
      hash != std::string::npos && hash > 0 && !fs::exists(fs::status(spec, ec))) {
    path = spec.substr(0, hash);
    preset_name = spec.substr(hash + 1);
    if (preset_name.empty()) throw InputError(spec + ": empty preset name after '#'");
  }
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw InputError(path + ": no such file");
  if (fs::is_directory(status)) {
    throw InputError(path + ": is a directory, not a transfer-function file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  // rdbuf extraction of an empty file sets failbit; that case is reported as
  // "empty" by the parser, so only a bad stream is a read error here.
  if (in.bad()) throw InputError(path + ": read error");
  return parse_transfer_function(text.str(), path, preset_name);
}

std::string to_json(const TransferFunction& tf,
                    std::optional<std::pair<double, double>> default_domain) {
  const auto triple = [](glm::dvec3 v) { return json::array({v.x, v.y, v.z}); };
  json colors = json::array(), attenuation = json::array(), isos = json::array();
  for (const ColorPoint& c : tf.color_points()) {
    colors.push_back(json::array({c.x, c.rgb.r, c.rgb.g, c.rgb.b}));
  }
  for (const AttenuationPoint& a : tf.attenuation_points()) {
    attenuation.push_back(json::array({a.x, a.tau}));
  }
  for (const Isosurface& i : tf.isosurfaces()) {
    isos.push_back({{"value", i.value}, {"opacity", i.opacity}, {"color", triple(i.rgb)}});
  }
  json j = json::object();
  if (tf.domain() || default_domain) {
    const auto [lo, hi] =
        tf.domain() ? *tf.domain() : tf.domain_or(default_domain->first, default_domain->second);
    j["domain"] = json::array({lo, hi});
  }
  j["colors"] = colors;
  j["attenuation"] = attenuation;
  if (!isos.empty()) j["isosurfaces"] = isos;
  return j.dump();
}

}  // namespace clrender
