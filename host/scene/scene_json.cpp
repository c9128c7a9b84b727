// The scene format's JSON (docs/scene_format.md): a document read through
// the key table (parse_scene), a scene file or the scene an image's metadata
// records (read_scene), and the scene written back (scene_to_json,
// write_scene).
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/scene.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/text.hpp"
#include "scene/scene_internal.hpp"

namespace clrender {

using namespace scene_detail;

namespace {

namespace fs = std::filesystem;
using detail::lower_extension;
using detail::one_line;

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

}  // namespace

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

}  // namespace clrender
