#pragma once
// The command line's scene keys: one CLI11 option per key of the scene format
// (clrender/scene.hpp), for `clrender` and `clrender serve` alike.
#include <CLI/CLI.hpp>
#include <clrender/scene.hpp>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace clrender::cli {

// One CLI11 option per key of the scene format, its value kept as text for
// apply_scene_values.
class SceneFlags {
 public:
  explicit SceneFlags(CLI::App& app) {
    const Scene defaults;
    for (const SceneKey& k : scene_keys()) {
      const std::string flag = k.name == "output" ? "-o,--output" : "--" + k.name;
      CLI::Option* option = nullptr;
      switch (k.kind) {
        case SceneKey::Kind::Value:
          option = app.add_option(flag, values_[k.name], k.help);
          break;
        case SceneKey::Kind::List:
          option = app.add_option(flag, lists_[k.name], k.help);
          break;
        case SceneKey::Kind::Vector3:
          option = app.add_option(flag, lists_[k.name], k.help)->delimiter(',')->expected(3);
          break;
        case SceneKey::Kind::Switch:
          option = app.add_flag(flag, switches_[k.name], k.help);
          break;
      }
      if (!k.value_type.empty()) option->type_name(k.value_type);
      const std::string shown = scene_value_text(defaults, k.name);
      if (k.kind == SceneKey::Kind::Value && !shown.empty()) option->default_str(shown);
      options_.push_back({k, option});
    }
  }

  /// The keys given on the command line, as apply_scene_values reads them.
  SceneValues given() {
    SceneValues values;
    for (const auto& [key, option] : options_) {
      if (option->count() == 0) continue;
      switch (key.kind) {
        case SceneKey::Kind::Value:
          values.push_back({key.name, {values_[key.name]}});
          break;
        case SceneKey::Kind::List:
        case SceneKey::Kind::Vector3:
          values.push_back({key.name, lists_[key.name]});
          break;
        case SceneKey::Kind::Switch:
          values.push_back({key.name, {switches_[key.name] ? "true" : "false"}});
          break;
      }
    }
    return values;
  }

  bool given(const std::string& name) const {
    for (const auto& [key, option] : options_) {
      if (key.name == name) return option->count() > 0;
    }
    return false;
  }

 private:
  std::map<std::string, std::string> values_;  // std::map: references stay valid
  std::map<std::string, std::vector<std::string>> lists_;
  std::map<std::string, bool> switches_;
  std::vector<std::pair<SceneKey, CLI::Option*>> options_;
};

}  // namespace clrender::cli
