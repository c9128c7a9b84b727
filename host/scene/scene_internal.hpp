#pragma once
// What the files of the scene format share (not part of the API): the value
// syntaxes (scene_values.cpp) and the key table (scene_keys.cpp), which the
// JSON reader and writer (scene_json.cpp) and the loaders (scene_load.cpp)
// go through. Each function's comment is at its definition.
#include <clrender/scene.hpp>
#include <functional>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace clrender::scene_detail {

using Json = nlohmann::ordered_json;
using Texts = std::vector<std::string>;

// --- Numbers and values as text (scene_values.cpp) ----------------------------

std::string format_number(double v);
Json json_number(double v);
double key_number(const std::string& text, const std::string& label);
int key_int(const std::string& text, const std::string& label);
bool key_bool(const std::string& text, const std::string& label);
std::vector<std::string> split(const std::string& text, char sep);
std::string color_text(glm::dvec3 rgb);
Json vec3_json(glm::dvec3 v);
glm::dvec3 key_vec3(const Texts& values, const std::string& label);

// --- The value syntaxes of the format (scene_values.cpp) ----------------------

void parse_size(const std::string& text, const std::string& label, int& w, int& h);
std::optional<glm::dvec4> parse_background(const std::string& text, const std::string& label);
std::string background_text(const glm::dvec4& c);
Isosurface parse_isosurface(const std::string& text, const std::string& label);
std::string isosurface_text(const Isosurface& iso);
Light parse_light(const std::string& text, const std::string& label);
std::string light_text(const Light& light);
ClipPlane parse_clip_plane(const std::string& text, const std::string& label);
std::string clip_plane_text(const ClipPlane& c);
std::optional<CropBox> parse_crop(const std::string& text, const std::string& label);
std::string crop_text(const CropBox& b);
std::optional<SliceView> parse_slice(const std::string& text, const std::string& label);
std::string slice_text(const SliceView& s);
bool is_inline(const std::string& value);
bool is_builtin(const std::string& spec);
std::pair<ProceduralField, int> parse_builtin(const std::string& spec, const std::string& label);
std::string resolve(const std::string& path, const std::string& base_dir);
std::string path_out(const std::string& path, const std::string& relative_to);
void check_spacing_scale(double k);

// --- The key table (scene_keys.cpp) -------------------------------------------

using Setter = std::function<void(Scene&, const Texts&, const std::string& label,
                                  const std::string& base_dir)>;
// Nothing: the key is absent (its default is "none" or "off").
using Getter = std::function<std::optional<Json>(const Scene&, const std::string& relative_to)>;

struct KeyDef {
  SceneKey key;
  Setter set;
  Getter get;
};

std::vector<KeyDef> key_table();

}  // namespace clrender::scene_detail
