// The value syntaxes of the scene format (docs/scene_format.md): numbers,
// colours, sizes, backgrounds, isosurfaces, lights, clip planes, crop boxes,
// slices, built-in fields and paths, each read from its text with a one-line
// error naming the key, and written back as text that reads back the same.
#include <charconv>
#include <clrender/error.hpp>
#include <clrender/scene.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "scene/scene_internal.hpp"

namespace clrender {
namespace scene_detail {

namespace fs = std::filesystem;

namespace {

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

std::string vec3_text(glm::dvec3 v) {
  return format_number(v.x) + "," + format_number(v.y) + "," + format_number(v.z);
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

}  // namespace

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

void check_spacing_scale(double k) {
  if (!(std::isfinite(k) && k > 0.0)) {
    throw InputError("spacing-scale: " + format_number(k) + " must be finite and > 0");
  }
}

}  // namespace scene_detail

using namespace scene_detail;

void Scene::validate() const {
  settings.validate();
  tuning.validate();
  camera.validate();
  check_spacing_scale(volume.spacing_scale);
  if (output.slice) slice_settings(*this).validate();
}

}  // namespace clrender
