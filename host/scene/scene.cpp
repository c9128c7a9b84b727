// The scene format (docs/scene_format.md): one table of keys, each with how
// its text is read into a Scene and how the Scene writes it back. The JSON
// reader, the writer, the CLI's flags and --help all go through the table.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <clrender/error.hpp>
#include <clrender/scene.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <sstream>

namespace clrender {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Texts = std::vector<std::string>;

// --- Numbers and values as text ---------------------------------------------

// Shortest text that reads back to the same double; integers without ".0".
std::string format_number(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

Json json_number(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return static_cast<long long>(v);
  return v;
}

// A key's number read as CLI11 reads a flag's (strtold, then rounded to
// double), so scene files and flags keep giving exactly the values they gave
// when CLI11 read both.
double key_number(const std::string& text, const std::string& label) {
  char* end = nullptr;
  const long double v = text.empty() ? 0.0L : std::strtold(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(double(v))) {
    throw InputError(label + ": '" + text + "' is not a finite number");
  }
  return double(v);
}

int key_int(const std::string& text, const std::string& label) {
  char* end = nullptr;
  const long long v = text.empty() ? 0 : std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || v < -1000000000LL || v > 1000000000LL) {
    throw InputError(label + ": '" + text + "' is not an integer");
  }
  return int(v);
}

bool key_bool(const std::string& text, const std::string& label) {
  if (text == "true" || text == "1") return true;
  if (text == "false" || text == "0") return false;
  throw InputError(label + ": '" + text + "' is not true or false");
}

// The whole of `item` as a finite number, or nothing (parts of a value:
// "VALUE:OPACITY:COLOR", "R,G,B").
std::optional<double> to_number(const std::string& item) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(item, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != item.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto at = text.find(sep, start);
    parts.push_back(text.substr(start, at == std::string::npos ? at : at - start));
    if (at == std::string::npos) return parts;
    start = at + 1;
  }
}

/// "#rrggbb" where that reads back exactly, else "r,g,b".
std::string color_text(glm::dvec3 rgb) {
  char hex[8];
  bool exact = true;
  int k[3];
  for (int i = 0; i < 3; ++i) {
    k[i] = int(std::lround(rgb[i] * 255.0));
    exact &= k[i] >= 0 && k[i] <= 255 && k[i] / 255.0 == rgb[i];
  }
  if (exact) {
    std::snprintf(hex, sizeof hex, "#%02x%02x%02x", k[0], k[1], k[2]);
    return hex;
  }
  return format_number(rgb.x) + "," + format_number(rgb.y) + "," + format_number(rgb.z);
}

std::string vec3_text(glm::dvec3 v) {
  return format_number(v.x) + "," + format_number(v.y) + "," + format_number(v.z);
}

Json vec3_json(glm::dvec3 v) { return {json_number(v.x), json_number(v.y), json_number(v.z)}; }

glm::dvec3 key_vec3(const Texts& values, const std::string& label) {
  const Texts parts = values.size() == 1 ? split(values[0], ',') : values;
  if (parts.size() != 3) throw InputError(label + ": needs 3 numbers X,Y,Z");
  return {key_number(parts[0], label), key_number(parts[1], label), key_number(parts[2], label)};
}

// --- The value syntaxes of the format -----------------------------------------

void parse_size(const std::string& text, const std::string& label, int& w, int& h) {
  int consumed = 0;
  if (std::sscanf(text.c_str(), "%dx%d%n", &w, &h, &consumed) != 2 ||
      consumed != int(text.size()) || w < 1 || h < 1) {
    throw InputError(label + ": '" + text + "' is not WIDTHxHEIGHT with positive integers");
  }
}

std::optional<glm::dvec4> parse_background(const std::string& text, const std::string& label) {
  if (text.empty()) return std::nullopt;
  std::vector<double> c;
  for (const std::string& part : split(text, ',')) {
    const std::optional<double> value = to_number(part);
    if (!value || !(*value >= 0.0 && *value <= 1.0)) {
      throw InputError(label + ": '" + text + "' is not R,G,B[,A] with values in [0, 1]");
    }
    c.push_back(*value);
  }
  if (c.size() != 3 && c.size() != 4) {
    throw InputError(label + ": '" + text + "' needs 3 or 4 values");
  }
  return glm::dvec4(c[0], c[1], c[2], c.size() == 4 ? c[3] : 1.0);
}

std::string background_text(const glm::dvec4& c) {
  return vec3_text(glm::dvec3(c)) + (c.a == 1.0 ? "" : "," + format_number(c.a));
}

// VALUE:OPACITY:COLOR, COLOR as #rrggbb or r,g,b.
Isosurface parse_isosurface(const std::string& text, const std::string& label) {
  const auto c1 = text.find(':');
  const auto c2 = c1 == std::string::npos ? c1 : text.find(':', c1 + 1);
  if (c2 == std::string::npos) {
    throw InputError(label + ": '" + text + "' is not VALUE:OPACITY:COLOR");
  }
  auto number = [&](const std::string& item, const char* what) {
    const std::optional<double> v = to_number(item);
    if (!v) {
      throw InputError(label + ": " + what + " '" + item + "' in '" + text + "' is not a number");
    }
    return *v;
  };
  Isosurface iso;
  iso.value = number(text.substr(0, c1), "value");
  iso.opacity = number(text.substr(c1 + 1, c2 - c1 - 1), "opacity");
  if (iso.opacity < 0.0 || iso.opacity > 1.0) {
    throw InputError(label + ": opacity " + text.substr(c1 + 1, c2 - c1 - 1) + " in '" + text +
                     "' is outside [0, 1]");
  }
  iso.rgb = parse_color(text.substr(c2 + 1), label + " " + text);
  return iso;
}

std::string isosurface_text(const Isosurface& iso) {
  return format_number(iso.value) + ":" + format_number(iso.opacity) + ":" + color_text(iso.rgb);
}

// DX,DY,DZ[:COLOR][:INTENSITY][:camera|world]; the direction points towards
// the light, in camera space (x right, y up, z towards the viewer) unless
// `world` is given.
Light parse_light(const std::string& text, const std::string& label) {
  const std::vector<std::string> parts = split(text, ':');
  const std::string usage =
      label + ": '" + text + "' is not DX,DY,DZ[:COLOR][:INTENSITY][:camera|world]";
  Light light;
  double xyz[3];
  int used = 0;
  if (std::sscanf(parts[0].c_str(), "%lf,%lf,%lf%n", &xyz[0], &xyz[1], &xyz[2], &used) != 3 ||
      used != int(parts[0].size())) {
    throw InputError(usage);
  }
  light.direction = {xyz[0], xyz[1], xyz[2]};
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    if (p == "camera" || p == "world") {
      light.camera_relative = p == "camera";
    } else if (p.find(',') != std::string::npos || (!p.empty() && p[0] == '#')) {
      light.rgb = parse_color(p, label + " " + text);
    } else if (const std::optional<double> v = to_number(p)) {
      light.intensity = *v;
    } else {
      throw InputError(usage);
    }
  }
  return light;
}

std::string light_text(const Light& light) {
  const Light plain;
  std::string text = vec3_text(light.direction);
  if (light.rgb != plain.rgb) text += ":" + color_text(light.rgb);
  if (light.intensity != plain.intensity) text += ":" + format_number(light.intensity);
  if (light.camera_relative != plain.camera_relative) {
    text += light.camera_relative ? ":camera" : ":world";
  }
  return text;
}

// N numbers separated by commas (every one finite), or a one-line error
// showing `form`.
std::vector<double> number_list(const std::string& text, std::size_t n, const char* form,
                                const std::string& label) {
  std::vector<double> v;
  const std::vector<std::string> parts = split(text, ',');
  for (const std::string& p : parts) {
    const std::optional<double> x = to_number(p);
    if (!x) break;
    v.push_back(*x);
  }
  if (parts.size() != n || v.size() != n) {
    throw InputError(label + ": '" + text + "' is not " + form + " (" + std::to_string(n) +
                     " finite numbers)");
  }
  return v;
}

// NX,NY,NZ,D: the half-space NX x + NY y + NZ z <= D is kept.
ClipPlane parse_clip_plane(const std::string& text, const std::string& label) {
  const std::vector<double> v = number_list(text, 4, "NX,NY,NZ,D", label);
  ClipPlane c{{v[0], v[1], v[2]}, v[3]};
  if (c.normal == glm::dvec3(0.0)) {
    throw InputError(label + ": '" + text + "' has a zero normal");
  }
  return c;
}

std::string clip_plane_text(const ClipPlane& c) {
  return vec3_text(c.normal) + "," + format_number(c.offset);
}

// X0,X1,Y0,Y1,Z0,Z1 with X0 < X1, Y0 < Y1, Z0 < Z1; empty: no crop box.
std::optional<CropBox> parse_crop(const std::string& text, const std::string& label) {
  if (text.empty()) return std::nullopt;
  const std::vector<double> v = number_list(text, 6, "X0,X1,Y0,Y1,Z0,Z1", label);
  CropBox b{{v[0], v[2], v[4]}, {v[1], v[3], v[5]}};
  for (int k = 0; k < 3; ++k) {
    if (!(b.lo[k] < b.hi[k])) {
      const std::string axis(1, char('X' + k));
      throw InputError(label + ": '" + text + "' has " + axis + "0 >= " + axis + "1");
    }
  }
  return b;
}

std::string crop_text(const CropBox& b) {
  return format_number(b.lo.x) + "," + format_number(b.hi.x) + "," + format_number(b.lo.y) + "," +
         format_number(b.hi.y) + "," + format_number(b.lo.z) + "," + format_number(b.hi.z);
}

// AXIS[:POSITION]; empty: no slice view.
std::optional<SliceView> parse_slice(const std::string& text, const std::string& label) {
  if (text.empty()) return std::nullopt;
  const auto colon = text.find(':');
  const std::string axis = text.substr(0, colon);
  const std::optional<double> position = colon == std::string::npos
                                             ? std::optional<double>(SliceView{}.position)
                                             : to_number(text.substr(colon + 1));
  if ((axis != "x" && axis != "y" && axis != "z") || !position) {
    throw InputError(label + ": '" + text +
                     "' is not AXIS[:POSITION] (x, y or z; position in [0, 1])");
  }
  return SliceView{axis[0] - 'x', *position};
}

std::string slice_text(const SliceView& s) {
  return std::string(1, char('x' + s.axis)) + ":" + format_number(s.position);
}

/// A `tf` value that is a transfer function written inline: JSON text (an
/// object, or a list of objects such as a preset file holds).
bool is_inline(const std::string& value) {
  const auto first = value.find_first_not_of(" \t\r\n");
  return first != std::string::npos && (value[first] == '{' || value[first] == '[');
}

bool is_builtin(const std::string& spec) { return spec.rfind("builtin:", 0) == 0; }

// builtin:NAME[:N] as a field and a grid size.
std::pair<ProceduralField, int> parse_builtin(const std::string& spec, const std::string& label) {
  std::string rest = spec.substr(std::string("builtin:").size());
  int n = kDefaultBuiltinGrid;
  if (auto colon = rest.find(':'); colon != std::string::npos) {
    const std::string count = rest.substr(colon + 1);
    std::size_t used = 0;
    try {
      n = std::stoi(count, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != count.size()) {
      throw InputError(label + " " + spec + ": grid size '" + count + "' is not an integer");
    }
    rest = rest.substr(0, colon);
  }
  try {
    return {ProceduralField::from_name(rest), n};
  } catch (const InputError& e) {
    throw InputError(label + " " + spec + ": " + e.what());
  }
}

// A path read from a scene file is relative to its folder.
std::string resolve(const std::string& path, const std::string& base_dir) {
  if (path.empty() || is_builtin(path) || is_inline(path) || base_dir.empty()) return path;
  const fs::path p(path);
  return p.is_absolute() ? path : (fs::path(base_dir) / p).lexically_normal().string();
}

// Written: absolute, or relative to `relative_to`.
std::string path_out(const std::string& path, const std::string& relative_to) {
  if (path.empty() || is_builtin(path)) return path;
  const fs::path absolute = fs::absolute(path).lexically_normal();
  if (relative_to.empty()) return absolute.string();
  return absolute.lexically_relative(fs::absolute(relative_to).lexically_normal()).string();
}

// --- The key table ------------------------------------------------------------

using Setter = std::function<void(Scene&, const Texts&, const std::string& label,
                                  const std::string& base_dir)>;
// Nothing: the key is absent (its default is "none" or "off").
using Getter = std::function<std::optional<Json>(const Scene&, const std::string& relative_to)>;

struct KeyDef {
  SceneKey key;
  Setter set;
  Getter get;
};

using K = SceneKey::Kind;

// Keys of one value with a text form, a number form, an integer form.
KeyDef text_key(const char* name, const char* help,
                std::function<void(Scene&, const std::string&, const std::string&)> set,
                std::function<std::optional<std::string>(const Scene&)> get) {
  return {{name, K::Value, help, "TEXT", {}},
          [set](Scene& s, const Texts& v, const std::string& label, const std::string&) {
            set(s, v[0], label);
          },
          [get](const Scene& s, const std::string&) -> std::optional<Json> {
            const std::optional<std::string> text = get(s);
            if (!text) return std::nullopt;
            return Json(*text);
          }};
}

// A key whose value is one of `choices`: its help is `before`, the choices
// as "a | b | c", then `after`.
KeyDef choice_key(const char* name, const std::string& before, std::vector<std::string> choices,
                  const std::string& after,
                  std::function<void(Scene&, const std::string&, const std::string&)> set,
                  std::function<std::optional<std::string>(const Scene&)> get) {
  std::string listed;
  for (const std::string& c : choices) listed += (listed.empty() ? "" : " | ") + c;
  KeyDef k = text_key(name, (before + listed + after).c_str(), std::move(set), std::move(get));
  k.key.choices = std::move(choices);
  return k;
}

template <typename Field>
KeyDef number_key(const char* name, const char* help, Field field) {
  return {{name, K::Value, help, "FLOAT", {}},
          [field](Scene& s, const Texts& v, const std::string& label, const std::string&) {
            field(s) = key_number(v[0], label);
          },
          [field](const Scene& s, const std::string&) -> std::optional<Json> {
            return json_number(field(s));
          }};
}

template <typename Field>
KeyDef int_key(const char* name, const char* help, Field field, bool zero_is_off = false) {
  return {
      {name, K::Value, help, "INT", {}},
      [field, zero_is_off](Scene& s, const Texts& v, const std::string& label, const std::string&) {
        const int n = key_int(v[0], label);
        if (zero_is_off && n < 0) throw InputError(label + ": " + v[0] + " is negative");
        field(s) = n;
      },
      [field, zero_is_off](const Scene& s, const std::string&) -> std::optional<Json> {
        const int n = field(s);
        if (zero_is_off && n == 0) return std::nullopt;
        return n;
      }};
}

template <typename Field>
KeyDef vec3_key(const char* name, const char* help, Field field, bool makes_explicit) {
  return {{name, K::Vector3, help, "FLOAT", {}},
          [field, makes_explicit](Scene& s, const Texts& v, const std::string& label,
                                  const std::string&) {
            field(s) = key_vec3(v, label);
            if (makes_explicit) s.camera.explicit_eye = true;
          },
          [field](const Scene& s, const std::string&) -> std::optional<Json> {
            if (!s.camera.explicit_eye) return std::nullopt;
            return vec3_json(field(s));
          }};
}

template <typename Item, typename Field>
KeyDef list_key(const char* name, const char* help, Field field,
                Item (*parse)(const std::string&, const std::string&),
                std::string (*text)(const Item&)) {
  return {{name, K::List, help, "TEXT", {}},
          [field, parse](Scene& s, const Texts& v, const std::string& label, const std::string&) {
            std::vector<Item> items;
            for (const std::string& t : v) items.push_back(parse(t, label));
            field(s) = std::move(items);
          },
          [field, text](const Scene& s, const std::string&) -> std::optional<Json> {
            const auto& items = field(s);
            if (items.empty()) return std::nullopt;
            Json a = Json::array();
            for (const Item& item : items) a.push_back(text(item));
            return a;
          }};
}

std::optional<std::string> unless_empty(const std::string& s) {
  return s.empty() ? std::nullopt : std::optional<std::string>(s);
}

// The format's keys in the order the CLI has always listed its flags (and so
// written them).
std::vector<KeyDef> key_table() {
  std::vector<KeyDef> t;
  t.push_back({{"volume", K::Value,
                "volume file (.nrrd, .nhdr, .nii, .nii.gz, .mhd, .mha; raw with --raw-dims), "
                "a DICOM folder or file, or builtin:NAME[:N] (coulomb, marschner-lobb, hydrogen, "
                "sphere, ramp)",
                "TEXT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string& dir) {
                 if (is_builtin(v[0])) parse_builtin(v[0], label);  // a bad name fails here
                 s.volume.spec = resolve(v[0], dir);
               },
               [](const Scene& s, const std::string& rel) -> std::optional<Json> {
                 return Json(path_out(s.volume.spec, rel));
               }});
  t.push_back({{"tf", K::Value,
                "transfer-function JSON file: clrender's or a ParaView preset (FILE#Name picks "
                "one from a list; a scene may hold it inline)",
                "TEXT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string& dir) {
                 const bool inline_tf = is_inline(v[0]);
                 // Inline: refused here, as a file is when it is read.
                 if (inline_tf) (void)parse_transfer_function(v[0], label + " (inline)");
                 s.tf.inline_json = inline_tf ? v[0] : "";
                 s.tf.path = inline_tf ? "" : resolve(v[0], dir);
               },
               [](const Scene& s, const std::string& rel) -> std::optional<Json> {
                 if (!s.tf.inline_json.empty()) {
                   Json j = Json::parse(s.tf.inline_json, nullptr, false);
                   return j.is_discarded() ? Json(s.tf.inline_json) : j;
                 }
                 if (s.tf.path.empty()) return std::nullopt;
                 return Json(path_out(s.tf.path, rel));
               }});
  t.push_back({{"raw-dims", K::Vector3, "raw volume: X,Y,Z samples (x fastest)", "INT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 const Texts parts = v.size() == 1 ? split(v[0], ',') : v;
                 if (parts.size() != 3) throw InputError(label + ": needs 3 integers X,Y,Z");
                 s.volume.raw_dims = glm::ivec3(key_int(parts[0], label), key_int(parts[1], label),
                                                key_int(parts[2], label));
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (!s.volume.raw_dims) return std::nullopt;
                 const glm::ivec3 d = *s.volume.raw_dims;
                 return Json{d.x, d.y, d.z};
               }});
  t.push_back(choice_key(
      "raw-type", "raw volume: ",
      {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32",
       "float64"},
      "",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.volume.raw_type = parse_sample_type(v, label);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.volume.raw_type)); }));
  t.push_back(choice_key(
      "raw-endian", "raw volume: ", {"little", "big"}, "",
      [](Scene& s, const std::string& v, const std::string& label) {
        if (v != "little" && v != "big") {
          throw InputError(label + ": '" + v + "' is not little or big");
        }
        s.volume.raw_byte_order = v == "big" ? ByteOrder::Big : ByteOrder::Little;
      },
      [](const Scene& s) {
        return std::optional<std::string>(s.volume.raw_byte_order == ByteOrder::Big ? "big"
                                                                                    : "little");
      }));
  t.push_back({{"raw-spacing", K::Vector3, "raw volume: spacing SX,SY,SZ (1,1,1)", "FLOAT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 s.volume.raw_spacing = key_vec3(v, label);
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (!s.volume.raw_spacing) return std::nullopt;
                 return vec3_json(*s.volume.raw_spacing);
               }});
  t.push_back(text_key(
      "series", "DICOM: the SeriesInstanceUID to read from a folder holding several",
      [](Scene& s, const std::string& v, const std::string&) { s.volume.series = v; },
      [](const Scene& s) { return unless_empty(s.volume.series); }));
  {
    KeyDef preset = text_key(
        "tf-preset", "built-in transfer function (see --list-presets)",
        [](Scene& s, const std::string& v, const std::string&) { s.tf.preset = v; },
        [](const Scene& s) { return unless_empty(s.tf.preset); });
    for (const PresetInfo& p : builtin_presets()) preset.key.choices.push_back(p.name);
    t.push_back(std::move(preset));
  }
  t.push_back(choice_key(
      "integral", "", {"scale-invariant", "standard"}, "",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.integral = parse_integral(v);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.integral)); }));
  t.push_back(choice_key(
      "blend", "", {"composite", "max", "min", "average"},
      ": the volume-rendering integral, or the field's "
      "maximum, minimum or mean along each ray (EXR gets a value channel)",
      [](Scene& s, const std::string& v, const std::string&) { s.settings.blend = parse_blend(v); },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.blend)); }));
  t.push_back(choice_key(
      "classification", "", {"preintegrated", "post"}, "",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.classification = parse_classification(v);
      },
      [](const Scene& s) {
        return std::optional<std::string>(to_string(s.settings.classification));
      }));
  t.push_back(int_key(
      "table-size", "pre-integration table resolution n (2..4096)",
      [](auto& s) -> auto& { return s.settings.table_size; }));
  t.push_back(list_key<Isosurface>(
      "iso", "isosurface VALUE:OPACITY:COLOR (data units; #rrggbb or r,g,b); repeatable",
      [](auto& s) -> auto& { return s.tf.iso; }, parse_isosurface, isosurface_text));
  t.push_back(number_key(
      "iso-width",
      "standard integral: an isosurface becomes an attenuation peak this wide "
      "(fraction of the domain)",
      [](auto& s) -> auto& { return s.settings.iso_peak_width; }));
  t.push_back(choice_key(
      "field", "", {"grid", "analytic"},
      ": sample a built-in field's grid, or evaluate it in the kernel",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.field_evaluation = parse_field_evaluation(v);
      },
      [](const Scene& s) {
        return std::optional<std::string>(to_string(s.settings.field_evaluation));
      }));
  t.push_back(choice_key(
      "silhouette", "", {"off", "exact", "approx"}, " (scale-invariant only)",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.silhouette = parse_silhouette(v);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.silhouette)); }));
  t.push_back(choice_key(
      "shading", "", {"none", "phong", "transmissive"}, "",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.shading = parse_shading(v);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.shading)); }));
  t.push_back(list_key<Light>(
      "light",
      "light DX,DY,DZ[:COLOR][:INTENSITY][:camera|world], towards the "
      "light; repeatable (default: one headlight)",
      [](auto& s) -> auto& { return s.settings.lights; }, parse_light, light_text));
  t.push_back(number_key(
      "ambient", "ambient intensity", [](auto& s) -> auto& { return s.settings.ambient; }));
  t.push_back(text_key(
      "specular", "specular colour r,g,b or #rrggbb",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.settings.specular = parse_color(v, label);
      },
      [](const Scene& s) { return std::optional<std::string>(color_text(s.settings.specular)); }));
  t.push_back(number_key(
      "shininess", "specular exponent", [](auto& s) -> auto& { return s.settings.shininess; }));
  t.push_back(number_key(
      "step", "sampling distance in voxels",
      [](auto& s) -> auto& { return s.settings.step_voxels; }));
  t.push_back(text_key(
      "size", "image size WxH",
      [](Scene& s, const std::string& v, const std::string& label) {
        parse_size(v, label, s.settings.width, s.settings.height);
      },
      [](const Scene& s) {
        return std::optional<std::string>(std::to_string(s.settings.width) + "x" +
                                          std::to_string(s.settings.height));
      }));
  t.push_back(number_key(
      "termination", "early ray termination opacity (1 = off)",
      [](auto& s) -> auto& { return s.settings.termination_opacity; }));
  {
    KeyDef clip = list_key<ClipPlane>(
        "clip",
        "clipping plane NX,NY,NZ,D: keep the half-space NX x + NY y + NZ z <= D (world); "
        "repeatable, at most 6",
        [](auto& s) -> auto& { return s.settings.clip_planes; }, parse_clip_plane,
        clip_plane_text);
    clip.set = [set = clip.set](Scene& s, const Texts& v, const std::string& label,
                                const std::string& dir) {
      if (v.size() > std::size_t(kMaxClipPlanes)) {
        throw InputError(label + ": " + std::to_string(v.size()) + " planes, at most " +
                         std::to_string(kMaxClipPlanes));
      }
      set(s, v, label, dir);
    };
    t.push_back(std::move(clip));
  }
  t.push_back(text_key(
      "crop", "crop box X0,X1,Y0,Y1,Z0,Z1: keep only this world-space box",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.settings.crop = parse_crop(v, label);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (!s.settings.crop) return std::nullopt;
        return crop_text(*s.settings.crop);
      }));
  t.push_back(number_key(
      "depth-threshold",
      "EXR depth channel Z: where a ray's opacity first reaches this, in (0, 1]",
      [](auto& s) -> auto& { return s.settings.depth_threshold; }));
  // Tuning: how the render is computed, not what it shows.
  t.push_back(int_key(
      "rays-per-item",
      "rays each work-item marches as vector lanes: 1, 4, 8, 16 (0 = 16 on "
      "CPUs, 1 elsewhere)",
      [](auto& s) -> auto& { return s.tuning.rays_per_item; }));
  t.push_back(choice_key(
      "voxel-layout", "", {"linear", "blocked"},
      ": the device's voxels in the volume's order (a CPU reads them in "
      "place) or in blocks of 32^3 cells (a copy of 1.1x; big volumes march faster)",
      [](Scene& s, const std::string& v, const std::string&) {
        s.tuning.voxel_layout = parse_voxel_layout(v);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (s.tuning.voxel_layout == VoxelLayout::Linear) return std::nullopt;
        return std::string(to_string(s.tuning.voxel_layout));
      }));
  t.push_back({{"prefetch-distance", K::Value,
                "segments ahead to prefetch each ray's voxels: 0 off, -1 for the device (4 on "
                "CPUs for volumes of 64 MiB or more, else 0)",
                "INT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 s.tuning.prefetch_distance = key_int(v[0], label);
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (s.tuning.prefetch_distance == -1) return std::nullopt;
                 return s.tuning.prefetch_distance;
               }});
  t.push_back({{"bricks", K::Vector3,
                "split the volume into X,Y,Z bricks, marched one pass each (the same image)",
                "INT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 const Texts parts = v.size() == 1 ? split(v[0], ',') : v;
                 if (parts.size() != 3) throw InputError(label + ": needs 3 integers X,Y,Z");
                 const glm::ivec3 b(key_int(parts[0], label), key_int(parts[1], label),
                                    key_int(parts[2], label));
                 for (int a = 0; a < 3; ++a) {
                   if (b[a] < 1 || b[a] > kMaxBricksPerAxis) {
                     throw InputError(label + ": " + std::to_string(b[a]) + " bricks along " +
                                      "xyz"[a] + " (must be 1 to " +
                                      std::to_string(kMaxBricksPerAxis) + ")");
                   }
                 }
                 s.tuning.bricks = b;
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 const glm::ivec3 b = s.tuning.bricks;
                 if (b == glm::ivec3(1)) return std::nullopt;
                 return Json{b.x, b.y, b.z};
               }});
  t.push_back(text_key(
      "slice",
      "draw the slice AXIS[:POSITION] (x|y|z, fraction of the box, default 0.5) with isolines "
      "instead of rendering",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.output.slice = parse_slice(v, label);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (!s.output.slice) return std::nullopt;
        return slice_text(*s.output.slice);
      }));
  t.push_back(int_key(
      "isolines", "slice view: equidistant isolines over the domain",
      [](auto& s) -> auto& { return s.output.isolines; }));
  t.push_back(text_key(
      "title", "a label for the scene (kept in scene files; used by the gallery)",
      [](Scene& s, const std::string& v, const std::string&) { s.title = v; },
      [](const Scene& s) { return unless_empty(s.title); }));
  t.push_back({{"no-empty-space-skipping", K::Switch,
                "march every segment (skipping empty macro-cells changes no pixel)", "", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 const bool off = v.empty() || key_bool(v[0], label);
                 s.tuning.empty_space_skipping = !off;
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (s.tuning.empty_space_skipping) return std::nullopt;
                 return Json(true);
               }});
  t.push_back(choice_key(
      "projection", "", {"perspective", "orthographic"}, "",
      [](Scene& s, const std::string& v, const std::string& label) {
        if (v != "perspective" && v != "orthographic") {
          throw InputError(label + ": '" + v + "' is not one of perspective, orthographic");
        }
        s.camera.projection =
            v == "perspective" ? Projection::Perspective : Projection::Orthographic;
      },
      [](const Scene& s) {
        return std::optional<std::string>(
            s.camera.projection == Projection::Perspective ? "perspective" : "orthographic");
      }));
  t.push_back(number_key(
      "azimuth", "orbit azimuth, degrees", [](auto& s) -> auto& { return s.camera.azimuth_deg; }));
  t.push_back(number_key(
      "elevation", "orbit elevation, degrees",
      [](auto& s) -> auto& { return s.camera.elevation_deg; }));
  t.push_back(number_key(
      "zoom", "zoom factor", [](auto& s) -> auto& { return s.camera.zoom; }));
  t.push_back(number_key(
      "fov", "vertical field of view, degrees", [](auto& s) -> auto& { return s.camera.fov_deg; }));
  t.push_back(vec3_key(
      "eye", "explicit eye X,Y,Z (world)", [](auto& s) -> auto& { return s.camera.eye; }, true));
  t.push_back(vec3_key(
      "look-at", "explicit look-at X,Y,Z", [](auto& s) -> auto& { return s.camera.look_at; },
      true));
  t.push_back(vec3_key(
      "up", "explicit up X,Y,Z", [](auto& s) -> auto& { return s.camera.up; }, false));
  t.push_back(number_key(
      "spacing-scale", "multiply spacing and origin by K (the same data, K times larger)",
      [](auto& s) -> auto& { return s.volume.spacing_scale; }));
  t.push_back(text_key(
      "background", "composite PNG output over R,G,B[,A]",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.background = parse_background(v, label);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (!s.background) return std::nullopt;
        return background_text(*s.background);
      }));
  t.push_back(text_key(
      "device",
      "OpenCL device name substring (env CLRENDER_DEVICE); several, comma-separated, render "
      "together (sort-last)",
      [](Scene& s, const std::string& v, const std::string&) { s.output.device = v; },
      [](const Scene& s) { return unless_empty(s.output.device); }));
  t.push_back(choice_key(
      "device-type", "", {"cpu", "gpu", "accelerator"}, " (env CLRENDER_DEVICE_TYPE)",
      [](Scene& s, const std::string& v, const std::string&) { s.output.device_type = v; },
      [](const Scene& s) { return unless_empty(s.output.device_type); }));
  t.push_back(text_key(
      "output", "output image (.png, .exr, .tif; with --turntable also .gif)",
      [](Scene& s, const std::string& v, const std::string&) { s.output.path = v; },
      [](const Scene& s) { return unless_empty(s.output.path); }));
  t.push_back(int_key(
      "sub-devices", "split each device into N sub-devices (device fission) and render on all",
      [](auto& s) -> auto& { return s.output.sub_devices; }, true));
  t.push_back(int_key(
      "frames", "render N timed frames and print a JSON line",
      [](auto& s) -> auto& { return s.output.frames; }, true));
  t.push_back(int_key(
      "turntable",
      "render N frames turning about the up axis (numbered files, and an "
      "animated GIF)",
      [](auto& s) -> auto& { return s.output.turntable; }, true));
  t.push_back(number_key(
      "fps", "turntable GIF frame rate", [](auto& s) -> auto& { return s.output.fps; }));
  return t;
}

const KeyDef* find_key(const std::vector<KeyDef>& table, const std::string& name) {
  for (const KeyDef& k : table) {
    if (k.key.name == name) return &k;
  }
  return nullptr;
}

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

// A JSON value of the format in the text form the keys read.
Texts texts_of(const std::string& key, const Json& value) {
  auto scalar = [&](const Json& v) -> std::string {
    if (v.is_string()) return v.get<std::string>();
    if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
    if (v.is_number()) return v.dump();
    throw InputError(key + ": must be a string, a number, a boolean or an array of them");
  };
  if (key == "tf" &&
      (value.is_object() || (value.is_array() && !value.empty() && value[0].is_object()))) {
    return {value.dump()};  // inline
  }
  if (!value.is_array()) return {scalar(value)};
  Texts out;
  for (const Json& v : value) out.push_back(scalar(v));
  return out;
}

Json scene_json(const Scene& scene, const SceneWriteOptions& options) {
  Json j = Json::object();
  for (const KeyDef& k : key_table()) {
    if (!options.output_path && k.key.name == "output") continue;
    if (std::optional<Json> v = k.get(scene, options.relative_to)) j[k.key.name] = std::move(*v);
  }
  return j;
}

// Figure 1(c): a red isosurface around each charge and a blue one enclosing
// them, over a faint haze.
TransferFunction coulomb_figure_1c() {
  return TransferFunction({{0.0, {0.55, 0.65, 1.0}}}, {{0.0, 0.0}, {0.08, 0.6}, {0.3, 0.0}},
                          {{2.4, 0.35, {0.15, 0.3, 1.0}}, {5.0, 0.55, {1.0, 0.15, 0.1}}});
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void check_spacing_scale(double k) {
  if (!(std::isfinite(k) && k > 0.0)) {
    throw InputError("spacing-scale: " + format_number(k) + " must be finite and > 0");
  }
}

}  // namespace

void Scene::validate() const {
  settings.validate();
  tuning.validate();
  camera.validate();
  check_spacing_scale(volume.spacing_scale);
  if (output.slice) slice_settings(*this).validate();
}

const char* to_string(SceneKey::Kind kind) {
  switch (kind) {
    case SceneKey::Kind::Value:
      return "value";
    case SceneKey::Kind::List:
      return "list";
    case SceneKey::Kind::Vector3:
      return "vector3";
    case SceneKey::Kind::Switch:
      return "switch";
  }
  return "value";
}

std::vector<SceneKey> scene_keys() {
  std::vector<SceneKey> keys;
  for (const KeyDef& k : key_table()) keys.push_back(k.key);
  return keys;
}

void apply_scene_values(Scene& scene, const SceneValues& values, const std::string& base_dir,
                        const std::string& key_prefix) {
  const std::vector<KeyDef> table = key_table();
  const bool explicit_before = scene.camera.explicit_eye;
  bool eye = false, look_at = false;
  for (const auto& [name, texts] : values) {
    const KeyDef* k = find_key(table, name);
    const std::string label = key_prefix + name;
    if (!k) throw InputError("unknown key '" + label + "'");
    if ((k->key.kind == K::Value && texts.size() != 1) ||
        (k->key.kind == K::Switch && texts.size() > 1) ||
        (k->key.kind == K::Vector3 && texts.size() != 1 && texts.size() != 3)) {
      throw InputError(label + ": expects " +
                       (k->key.kind == K::Vector3 ? "3 numbers" : "one value") + ", got " +
                       std::to_string(texts.size()));
    }
    k->set(scene, texts, label, base_dir);
    eye |= name == "eye";
    look_at |= name == "look-at";
  }
  const std::string& p = key_prefix;
  if (eye != look_at && !explicit_before) {
    throw InputError(p + "eye and " + p + "look-at must be given together");
  }
  if (!scene.tf.preset.empty() && (!scene.tf.path.empty() || !scene.tf.inline_json.empty())) {
    throw InputError(p + "tf and " + p + "tf-preset: give one, not both");
  }
  if (scene.volume.raw_spacing && !scene.volume.raw_dims) {
    throw InputError(p + "raw-spacing needs " + p + "raw-dims");
  }
}

std::string scene_value_text(const Scene& scene, const std::string& key) {
  const std::vector<KeyDef> table = key_table();
  const KeyDef* k = find_key(table, key);
  if (!k) throw InputError("unknown key '" + key + "'");
  const std::optional<Json> v = k->get(scene, "");
  if (!v) return "";
  auto text = [](const Json& j) -> std::string {
    if (j.is_string()) return j.get<std::string>();
    if (j.is_boolean()) return j.get<bool>() ? "true" : "false";
    if (j.is_number()) return format_number(j.get<double>());
    return j.dump();
  };
  if (!v->is_array() || key == "tf") return text(*v);
  std::string joined;
  for (const Json& item : *v) joined += (joined.empty() ? "" : ",") + text(item);
  return joined;
}

Scene parse_scene(const std::string& json, const std::string& source_name,
                  const std::string& base_dir) {
  Json j;
  try {
    j = Json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source_name + ": invalid JSON: " + one_line(e.what()));
  }
  if (!j.is_object()) throw InputError(source_name + ": the top level must be an object");
  Scene scene;
  try {
    SceneValues values;
    for (const auto& [key, value] : j.items()) values.emplace_back(key, texts_of(key, value));
    apply_scene_values(scene, values, base_dir);
    scene.validate();
  } catch (const InputError& e) {
    throw InputError(source_name + ": " + e.what());
  }
  return scene;
}

Scene read_scene(const std::string& path) {
  const std::string dir = fs::path(path).parent_path().string();
  const std::string ext = lower_extension(path);
  if (ext == ".png" || ext == ".exr" || ext == ".tif" || ext == ".tiff") {
    const ImageMetadata metadata = read_image_metadata(path);
    const std::string text = metadata.scene.empty() ? metadata.description : metadata.scene;
    if (text.empty()) throw InputError(path + ": the image records no clrender scene");
    return parse_scene(text, path, dir);
  }
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, not a scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read the scene file");
  return parse_scene(text.str(), path, dir);
}

std::string scene_to_json(const Scene& scene, const SceneWriteOptions& options) {
  Json j = scene_json(scene, options);
  if (!options.defaults) {
    const Json defaults = scene_json(Scene{}, options);
    for (const auto& [key, value] : defaults.items()) {
      if (j.contains(key) && j[key] == value) j.erase(key);
    }
  }
  // Invalid UTF-8 (a title from a command line) is replaced, not thrown.
  const auto replace = nlohmann::json::error_handler_t::replace;
  return options.pretty ? j.dump(2, ' ', false, replace) + "\n" : j.dump(-1, ' ', false, replace);
}

void write_scene(const std::string& path, const Scene& scene) {
  const fs::path dir = fs::path(path).parent_path();
  SceneWriteOptions options;
  options.relative_to = dir.empty() ? "." : dir.string();
  const std::string text = scene_to_json(scene, options);
  const std::string temporary = path + ".tmp-" + std::to_string(::getpid());
  std::ofstream out(temporary, std::ios::binary);
  out << text;
  out.close();
  std::error_code ec;
  if (out.fail() || (fs::rename(temporary, path, ec), ec)) {
    fs::remove(temporary, ec);
    throw InputError("cannot write the scene file " + path);
  }
}

namespace {

// The raw layout of a source with raw_dims.
RawLayout raw_layout_of(const VolumeSource& v) {
  RawLayout layout;
  layout.dims = *v.raw_dims;
  layout.type = v.raw_type;
  layout.byte_order = v.raw_byte_order;
  if (v.raw_spacing) layout.spacing = *v.raw_spacing;
  return layout;
}

// Throws unless the source names raw-spacing only with raw-dims.
void check_raw_keys(const VolumeSource& v) {
  if (!v.raw_dims && v.raw_spacing) throw InputError("raw-spacing needs raw-dims");
}

ReadOptions read_options_of(const VolumeSource& v) {
  ReadOptions options;
  options.series = v.series;
  return options;
}

}  // namespace

Volume load_volume(const Scene& scene) {
  const VolumeSource& v = scene.volume;
  check_raw_keys(v);
  Volume volume = [&] {
    if (v.raw_dims) return read_raw(v.spec, raw_layout_of(v));
    if (!is_builtin(v.spec)) return read_volume(v.spec, read_options_of(v));
    const auto [field, n] = parse_builtin(v.spec, "volume");
    return Volume::from_field(field, n);
  }();
  if (v.spacing_scale != 1.0) volume = volume.scaled(v.spacing_scale);
  return volume;
}

std::optional<VolumeGrid> volume_grid(const Scene& scene) {
  const VolumeSource& v = scene.volume;
  check_raw_keys(v);
  // Warnings come with load_volume_part's read, not twice.
  Log quiet;
  ReadOptions options = read_options_of(v);
  options.log = &quiet;
  std::optional<VolumeGrid> grid;
  if (v.raw_dims) {
    grid = read_raw_grid(v.spec, raw_layout_of(v), options);
  } else if (!is_builtin(v.spec)) {
    grid = read_volume_grid(v.spec, options);
  }
  if (grid && v.spacing_scale != 1.0) {
    // As Volume::scaled, which load_volume_part applies.
    check_spacing_scale(v.spacing_scale);
    grid->spacing *= v.spacing_scale;
    grid->origin *= v.spacing_scale;
  }
  return grid;
}

Volume load_volume_part(const Scene& scene, VoxelBox box) {
  const VolumeSource& v = scene.volume;
  check_raw_keys(v);
  if (!v.raw_dims && is_builtin(v.spec)) {
    throw InputError(v.spec + ": a built-in field has no file to read a box of; load the whole");
  }
  Volume part = v.raw_dims ? read_raw_part(v.spec, raw_layout_of(v), box)
                           : read_volume_part(v.spec, box, read_options_of(v));
  if (v.spacing_scale != 1.0) part = part.scaled(v.spacing_scale);
  return part;
}

TransferFunction load_transfer_function(const Scene& scene, const Volume& volume) {
  const TransferFunctionSource& t = scene.tf;
  if (int(!t.path.empty()) + int(!t.inline_json.empty()) + int(!t.preset.empty()) > 1) {
    throw InputError("tf and tf-preset: give one, not both");
  }
  std::optional<TransferFunction> chosen;
  if (!t.preset.empty()) chosen = builtin_preset(t.preset);
  if (!t.inline_json.empty()) chosen = parse_transfer_function(t.inline_json, "tf (inline)");
  if (!t.path.empty()) chosen = read_transfer_function(t.path);
  if (t.iso.empty()) {
    if (chosen) return *chosen;
    if (volume.field() && volume.field()->kind == FieldKind::Coulomb) return coulomb_figure_1c();
    return TransferFunction::default_for_volume();
  }
  // `iso` adds to the chosen function's isosurfaces; without one only they render.
  std::vector<Isosurface> all = chosen ? chosen->isosurfaces() : std::vector<Isosurface>{};
  all.insert(all.end(), t.iso.begin(), t.iso.end());
  return chosen ? chosen->with_isosurfaces(all) : TransferFunction::isosurfaces_only(all);
}

std::vector<Device> open_devices(const Scene& scene) {
  const SceneOutput& out = scene.output;
  const std::optional<DeviceType> type =
      out.device_type.empty() ? std::nullopt
                              : std::optional(parse_device_type(out.device_type, "device-type"));
  // "A,B": two names; "," two default choices.
  std::vector<std::string> names(1);
  for (char c : out.device) {
    if (c == ',') {
      names.emplace_back();
    } else {
      names.back() += c;
    }
  }
  if (out.sub_devices < 0 || out.sub_devices > 64) {
    throw InputError("sub-devices: " + std::to_string(out.sub_devices) + " is outside [0, 64]");
  }
  std::vector<Device> devices;
  for (const std::string& n : names) {
    Device d(DeviceSelector{n, type});
    if (out.sub_devices <= 1) {
      devices.push_back(std::move(d));
      continue;
    }
    for (Device& part : d.split(out.sub_devices)) devices.push_back(std::move(part));
  }
  return devices;
}

SliceSettings slice_settings(const Scene& scene) {
  SliceSettings s;
  const SliceView view = scene.output.slice.value_or(SliceView{});
  s.axis = view.axis;
  s.position = view.position;
  s.isolines = scene.output.isolines;
  s.width = scene.settings.width;
  s.height = scene.settings.height;
  s.field_evaluation = scene.settings.field_evaluation;
  return s;
}

Camera turntable_camera(const Camera& camera, int k, int n) {
  Camera frame = camera;
  const double degrees = 360.0 * k / n;
  if (!camera.explicit_eye) {
    frame.azimuth_deg = camera.azimuth_deg + degrees;
    return frame;
  }
  // Rodrigues' rotation of the eye about the up axis through the look-at point.
  const double t = degrees * M_PI / 180.0;
  const glm::dvec3 axis = glm::normalize(camera.up), v = camera.eye - camera.look_at;
  frame.eye = camera.look_at + v * std::cos(t) + glm::cross(axis, v) * std::sin(t) +
              axis * glm::dot(axis, v) * (1.0 - std::cos(t));
  return frame;
}

}  // namespace clrender
