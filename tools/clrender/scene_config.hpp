#pragma once
// Scene files: a render's whole command line as one JSON object, read and
// written through CLI11's config mechanism, so flags given on the command
// line override the file and every flag is allowed in it. Keys are the long
// flag names without "--"; repeatable and vector flags take arrays:
//
//   {"volume": "builtin:coulomb", "iso": ["5:0.55:#ff2600", "2.4:0.35:#264dff"],
//    "shading": "transmissive", "light": ["0.3,0.4,1", "0.2,0.3,-1:0.9"],
//    "eye": [3, 0, 0], "size": "512x512"}
//
// Relative file paths (volume, tf) are taken relative to the scene file, and
// written relative to it. "tf" may also hold a transfer function inline (a
// JSON object), so one file carries the whole render. docs/scene_format.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace clrender::cli {

/// Whether a --tf value is a transfer function written inline: JSON text
/// (an object, or a list of objects such as a preset file holds).
inline bool is_inline(const std::string& value) {
  const auto first = value.find_first_not_of(" \t\r\n");
  return first != std::string::npos && (value[first] == '{' || value[first] == '[');
}

class JsonSceneConfig : public CLI::Config {
 public:
  /// `scene_dir`: the folder of the scene file, for relative paths.
  explicit JsonSceneConfig(std::filesystem::path scene_dir) : dir_(std::move(scene_dir)) {}

  /// Read this scene text instead of the file (a scene from image metadata).
  void set_scene_text(std::string text) { text_ = std::move(text); }

  std::vector<CLI::ConfigItem> from_config(std::istream& in) const override {
    nlohmann::json j;
    try {
      j = text_.empty() ? nlohmann::json::parse(in) : nlohmann::json::parse(text_);
    } catch (const nlohmann::json::exception& e) {
      throw CLI::ConversionError("scene file: invalid JSON: " + one_line(e.what()));
    }
    if (!j.is_object()) throw CLI::ConversionError("scene file: the top level must be an object");
    std::vector<CLI::ConfigItem> items;
    for (const auto& [key, value] : j.items()) {
      CLI::ConfigItem item;
      item.name = key;
      if (key == "tf" &&
          (value.is_object() || (value.is_array() && !value.empty() && value[0].is_object()))) {
        item.inputs.push_back(value.dump());  // inline; main.cpp parses it
      } else if (value.is_array()) {
        for (const auto& v : value) item.inputs.push_back(scalar(key, v));
      } else {
        item.inputs.push_back(scalar(key, value));
      }
      if ((key == "volume" || key == "tf") && item.inputs.size() == 1) {
        item.inputs[0] = resolve(item.inputs[0]);
      }
      items.push_back(std::move(item));
    }
    return items;
  }

  /// Where the scene will be written: file paths are written relative to it.
  /// Empty: absolute paths (for scenes kept in image metadata).
  void set_write_dir(std::filesystem::path dir) { write_dir_ = std::move(dir); }

  std::string to_config(const CLI::App* app, bool default_also, bool, std::string) const override {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (const CLI::Option* opt : app->get_options()) {
      const std::string name = opt->get_single_name();
      if (name.empty() || !opt->get_configurable() || name == "help") continue;
      std::vector<std::string> values = opt->results();
      if (values.empty() && default_also && !opt->get_default_str().empty()) {
        values = {opt->get_default_str()};
      }
      if (values.empty()) continue;
      const bool list = opt->get_expected_max() > 1 || opt->get_items_expected_max() > 1;
      if ((name == "volume" || name == "tf") && values.size() == 1) {
        j[name] = path_or_inline(values[0]);
      } else if (list || values.size() > 1) {
        nlohmann::ordered_json a = nlohmann::ordered_json::array();
        for (const std::string& v : values) a.push_back(typed(v));
        j[name] = a;
      } else {
        j[name] = typed(values[0]);
      }
    }
    return j.dump(2) + "\n";
  }

 private:
  static std::string one_line(std::string s) {
    for (char& c : s) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    return s;
  }

  static std::string scalar(const std::string& key, const nlohmann::json& v) {
    if (v.is_string()) return v.get<std::string>();
    if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
    if (v.is_number()) return v.dump();
    throw CLI::ConversionError("scene file: '" + key +
                               "' must be a string, a number, a boolean or an array of them");
  }

  // Numbers stay numbers in written scenes, so they read naturally.
  static nlohmann::ordered_json typed(const std::string& s) {
    try {
      std::size_t used = 0;
      const double d = std::stod(s, &used);
      if (used == s.size()) {
        // Integral values as integers, so integer flags read them back.
        if (d == std::floor(d) && std::abs(d) < 1e15) return static_cast<long long>(d);
        return d;
      }
    } catch (const std::exception&) {
    }
    if (s == "true") return true;
    if (s == "false") return false;
    return s;
  }

  std::string resolve(const std::string& path) const {
    if (path.rfind("builtin:", 0) == 0 || path.empty() || is_inline(path)) return path;
    const std::filesystem::path p(path);
    return p.is_absolute() ? path : (dir_ / p).lexically_normal().string();
  }

  // An inline transfer function stays JSON; a file path (relative to the
  // working directory or absolute) becomes relative to the written scene.
  nlohmann::ordered_json path_or_inline(const std::string& value) const {
    if (is_inline(value)) return nlohmann::ordered_json::parse(value);
    if (value.rfind("builtin:", 0) == 0 || value.empty()) return value;
    const std::filesystem::path absolute = std::filesystem::absolute(value).lexically_normal();
    if (write_dir_.empty()) return absolute.string();
    return absolute.lexically_relative(std::filesystem::absolute(write_dir_).lexically_normal())
        .string();
  }

  std::filesystem::path dir_, write_dir_;
  std::string text_;
};

/// The value of --scene on the command line ("--scene F" or "--scene=F"),
/// read before parsing so the formatter knows the file's folder.
inline std::string find_scene_argument(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scene" && i + 1 < argc) return argv[i + 1];
    if (a.rfind("--scene=", 0) == 0) return a.substr(8);
  }
  return {};
}

inline std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

/// The scene as image metadata: ImageDescription (every format with room for
/// text, TIFF included) and clrender:scene hold the same compact JSON, which
/// `clrender --scene IMAGE` renders again.
inline ImageMetadata metadata_for(const nlohmann::ordered_json& scene) {
  const std::string text = scene.dump();
  return {text, text};
}

/// --scene IMAGE: the scene an image records in its metadata (clrender:scene,
/// else ImageDescription) replaces the file's text; other files are left to
/// CLI11 to read.
inline void use_scene_of_image(const std::string& scene, JsonSceneConfig& config) {
  const std::string ext = lower_extension(scene);
  if (ext != ".png" && ext != ".exr" && ext != ".tif" && ext != ".tiff") return;
  const ImageMetadata metadata = read_image_metadata(scene);
  const std::string text = metadata.scene.empty() ? metadata.description : metadata.scene;
  if (text.empty()) throw InputError(scene + ": the image records no clrender scene");
  config.set_scene_text(text);
}

}  // namespace clrender::cli
