// The scene format in the library (clrender/scene.hpp): JSON -> Scene -> JSON
// keeps every key, image metadata and the gallery's files read back, bad
// input is one line naming the source and the key, and the defaults are
// those the CLI has always written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/scene.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

namespace fs = std::filesystem;
using clrender::InputError;
using clrender::Scene;
using clrender::SceneWriteOptions;
using nlohmann::json;

namespace {

// Every key of the format with a value other than its default, written in
// the writer's own form (tf-preset apart: it excludes tf; blend is written
// at its default, as silhouette is: a blend mode refuses the shading here,
// so it gets a scene of its own below).
const char* kEveryKey = R"({
  "volume": "data/v.raw", "tf": "tfs/skin.json", "raw-dims": [4, 3, 2],
  "raw-type": "uint16", "raw-endian": "big", "raw-spacing": [1, 0.5, 2], "series": "1.2.3",
  "integral": "standard", "blend": "composite", "classification": "post", "table-size": 128,
  "iso": ["5:0.55:#ff2600", "2.4:0.35:0.1,0.2,0.3"], "iso-width": 0.05, "field": "analytic",
  "silhouette": "off", "shading": "transmissive",
  "light": ["0.3,0.4,1", "0.2,0.3,-1:#ffeedd:0.8:world"], "ambient": 0.1,
  "specular": "#808080", "shininess": 16, "step": 0.37, "size": "20x16",
  "termination": 0.95, "clip": ["1,0,0,0.5", "0,-2,1,0.25"], "crop": "-1,0.5,-0.5,1,0,2",
  "depth-threshold": 0.3, "rays-per-item": 4, "bricks": [2, 1, 3], "slice": "y:0.3",
  "isolines": 8,
  "title": "every key", "no-empty-space-skipping": true, "projection": "orthographic",
  "azimuth": 30.5, "elevation": -15, "zoom": 1.2, "fov": 45, "eye": [3, 1, 0],
  "look-at": [0, 1, 0], "up": [0, 0, 1], "spacing-scale": 2, "background": "0,0,0,0.5",
  "device": "pthread", "device-type": "cpu", "sub-devices": 2, "voxel-layout": "blocked",
  "prefetch-distance": 6, "output": "out.exr", "frames": 3,
  "turntable": 4, "fps": 12
})";

std::string relative_to(const std::string& dir, const Scene& scene) {
  SceneWriteOptions options;
  options.relative_to = dir;
  return clrender::scene_to_json(scene, options);
}

void expect_one_line_error(const std::string& text, const std::string& source,
                           const std::vector<std::string>& must_contain) {
  try {
    (void)clrender::parse_scene(text, source, "/scenes");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(what.rfind(source + ": ", 0), 0u) << what;
    for (const std::string& s : must_contain) EXPECT_NE(what.find(s), std::string::npos) << what;
  }
}

}  // namespace

TEST(Scene, RoundTripKeepsEveryKeyOfTheFormat) {
  const json written = json::parse(
      relative_to("/scenes", clrender::parse_scene(kEveryKey, "every.json", "/scenes")));
  EXPECT_EQ(written, json::parse(kEveryKey));
  std::set<std::string> keys;
  for (const clrender::SceneKey& k : clrender::scene_keys()) keys.insert(k.name);
  const json every = json::parse(kEveryKey);
  for (const auto& [key, value] : every.items()) keys.erase(key);
  EXPECT_EQ(keys, std::set<std::string>{"tf-preset"});
  const std::string blend = R"({"blend": "max", "volume": "builtin:sphere:16"})";
  EXPECT_EQ(json::parse(clrender::scene_to_json(clrender::parse_scene(blend, "b", ""),
                                                {"", false, true, true})),
            json::parse(blend));

  // The preset, and a transfer function written inline, which stays inline.
  const std::string preset = R"({"tf-preset": "mri", "volume": "builtin:sphere:16"})";
  EXPECT_EQ(json::parse(clrender::scene_to_json(clrender::parse_scene(preset, "p", ""),
                                                {"", false, true, true})),
            json::parse(preset));
  const std::string inline_tf =
      R"({"tf": {"colors": [[0, 1, 0.5, 0]], "attenuation": [[0, 0], [1, 2]]}})";
  const Scene s = clrender::parse_scene(inline_tf, "i", "/scenes");
  EXPECT_TRUE(s.tf.path.empty());
  EXPECT_EQ(json::parse(clrender::scene_to_json(s, {"", false, true, true})),
            json::parse(inline_tf));
}

TEST(Scene, PathsAreRelativeToTheSceneAndWrittenRelativeToTheTarget) {
  const Scene s = clrender::parse_scene(R"({"volume": "../data/v.nrrd", "tf": "tf.json"})",
                                        "s.json", "/work/scenes");
  EXPECT_EQ(s.volume.spec, "/work/data/v.nrrd");
  EXPECT_EQ(s.tf.path, "/work/scenes/tf.json");
  const json elsewhere = json::parse(relative_to("/work/other", s));
  EXPECT_EQ(elsewhere.at("volume"), "../data/v.nrrd");
  EXPECT_EQ(elsewhere.at("tf"), "../scenes/tf.json");
  SceneWriteOptions absolute;
  absolute.pretty = false;
  const std::string compact = clrender::scene_to_json(s, absolute);
  EXPECT_EQ(compact.find('\n'), std::string::npos);
  EXPECT_EQ(json::parse(compact).at("tf"), "/work/scenes/tf.json");
}

TEST(Scene, DefaultsAreTheOnesTheCliHasAlwaysWritten) {
  // clrender --save-scene s.json before the scene moved into the library,
  // plus the keys added since (blend, depth-threshold).
  const json before = json::parse(R"({
    "volume": "builtin:coulomb", "raw-type": "uint8", "raw-endian": "little",
    "integral": "scale-invariant", "blend": "composite", "classification": "preintegrated",
    "table-size": 256,
    "iso-width": 0.02, "field": "grid", "silhouette": "off", "shading": "none",
    "ambient": 0.2, "specular": "0.5,0.5,0.5", "shininess": 32, "step": 0.5,
    "size": "512x512", "termination": 0.99, "depth-threshold": 0.5, "rays-per-item": 0,
    "isolines": 16,
    "projection": "perspective", "azimuth": 0, "elevation": 0, "zoom": 1, "fov": 30,
    "spacing-scale": 1, "output": "clrender.png", "fps": 10})");
  EXPECT_EQ(json::parse(clrender::scene_to_json(Scene{})), before);
  // Without defaults only what differs is written.
  Scene s;
  s.camera.azimuth_deg = 30.0;
  EXPECT_EQ(json::parse(clrender::scene_to_json(s, {"", false, false, true})),
            json::parse(R"({"azimuth": 30})"));
  EXPECT_EQ(clrender::scene_value_text(Scene{}, "size"), "512x512");
  EXPECT_EQ(clrender::scene_value_text(Scene{}, "eye"), "");
}

TEST(Scene, FromImageMetadata) {
  const fs::path dir = fs::temp_directory_path() / ("clrender_scene_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Scene s = clrender::parse_scene(R"({"volume": "builtin:ramp:8", "azimuth": 20,
      "iso": ["0.5:0.5:#ffffff"], "size": "4x3"})",
                                  "s", "");
  SceneWriteOptions metadata;
  metadata.pretty = false;
  metadata.output_path = false;
  const std::string text = clrender::scene_to_json(s, metadata);
  for (const char* name : {"a.png", "a.exr", "a.tif"}) {
    const std::string path = (dir / name).string();
    clrender::write_image(path, clrender::Image(4, 3), std::nullopt, {text, text});
    EXPECT_EQ(clrender::scene_to_json(clrender::read_scene(path), metadata), text) << name;
  }
  clrender::write_image((dir / "bare.png").string(), clrender::Image(2, 2));
  EXPECT_THROW((void)clrender::read_scene((dir / "bare.png").string()), InputError);
  fs::remove_all(dir);
}

TEST(Scene, EveryGallerySceneParsesAndRoundTrips) {
  int scenes = 0;
  const fs::path dir = fs::path(CLRENDER_SOURCE_DIR) / "tools/gallery/scenes";
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind("fig", 0) != 0) continue;
    ++scenes;
    const Scene s = clrender::read_scene(entry.path().string());
    const std::string written = relative_to(dir.string(), s);
    EXPECT_EQ(relative_to(dir.string(), clrender::parse_scene(written, "again", dir.string())),
              written)
        << entry.path();
    // Every key of the file is written back with the same value; a value
    // written in another form ("0.2,0.3,-1:1.0" as "0.2,0.3,-1") reads as
    // the same scene.
    const json file = json::parse(std::ifstream(entry.path()));
    const json out = json::parse(written);
    for (const auto& [key, value] : file.items()) {
      ASSERT_TRUE(out.contains(key)) << entry.path() << ": " << key;
      if (out.at(key) == value) continue;
      // (A structured binding cannot be captured in C++17: clang refuses it.)
      auto alone = [&, name = key](const json& v) {
        return relative_to(dir.string(),
                           clrender::parse_scene(json{{name, v}}.dump(), "k", dir.string()));
      };
      EXPECT_EQ(alone(out.at(key)), alone(value)) << entry.path() << ": " << key;
    }
  }
  EXPECT_GE(scenes, 20);
}

TEST(Scene, BadInputIsOneLineNamingTheSourceAndTheKey) {
  expect_one_line_error(R"({"azimut": 30})", "typo.json", {"unknown key", "azimut"});
  expect_one_line_error(R"({"camera": {"azimuth": 30}})", "nested.json", {"camera"});
  expect_one_line_error(R"({"volume": "builtin:ramp", )", "broken.json", {"invalid JSON"});
  expect_one_line_error("", "empty.json", {"invalid JSON"});
  expect_one_line_error(R"({"azimuth": 30} {"zoom": 2})", "trailing.json", {"invalid JSON"});
  expect_one_line_error("[1, 2]", "list.json", {"object"});
  expect_one_line_error(R"({"azimuth": 1e999})", "huge.json", {"invalid JSON"});
  expect_one_line_error(R"({"step": "nan"})", "nan.json", {"step", "nan"});
  expect_one_line_error(R"({"size": "12by4"})", "size.json", {"size", "12by4"});
  expect_one_line_error(R"({"eye": [1, 2]})", "eye.json", {"eye"});
  expect_one_line_error(R"({"eye": [1, 2, 3]})", "eye.json", {"eye", "look-at"});
  expect_one_line_error(R"({"iso": ["0.5:1.5:#ffffff"]})", "iso.json", {"iso", "opacity"});
  expect_one_line_error(R"({"light": ["0,0"]})", "light.json", {"light"});
  expect_one_line_error(R"({"volume": "builtin:teapot"})", "v.json", {"volume", "teapot"});
  expect_one_line_error(R"({"frames": -1})", "f.json", {"frames"});
  expect_one_line_error(R"({"table-size": 2.5})", "t.json", {"table-size"});
  expect_one_line_error(R"({"zoom": 0})", "z.json", {"zoom"});
  expect_one_line_error(R"({"tf": "a.json", "tf-preset": "mri"})", "tf.json", {"not both"});
  expect_one_line_error(R"({"raw-spacing": [1, 1, 1]})", "r.json", {"raw-spacing needs raw-dims"});
  expect_one_line_error(R"({"spacing-scale": -3})", "k.json", {"spacing-scale"});
  expect_one_line_error(R"({"slice": "w:0.5"})", "s.json", {"slice", "AXIS"});
  expect_one_line_error(R"({"tf": {"colors": [[0, 1, 1, 1]], "attenuation": [[0, -1]]}})",
                        "inline.json", {"tf (inline)", "attenuation"});
  try {
    (void)clrender::read_scene("/nonexistent/missing.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos) << e.what();
  }
}

TEST(Scene, FlagsOverrideTheFileAndAListReplacesTheWholeList) {
  Scene s = clrender::parse_scene(
      R"({"light": ["0,0,1", "1,0,0"], "azimuth": 10, "eye": [3, 0, 0], "look-at": [0, 0, 0]})",
      "s", "");
  clrender::apply_scene_values(s, {{"light", {"0,1,0"}}, {"azimuth", {"60"}}, {"eye", {"1,2,3"}}},
                               "", "--");
  ASSERT_EQ(s.settings.lights.size(), 1u);
  EXPECT_EQ(s.settings.lights[0].direction, glm::dvec3(0, 1, 0));
  EXPECT_EQ(s.camera.azimuth_deg, 60.0);
  EXPECT_EQ(s.camera.eye, glm::dvec3(1, 2, 3));  // look-at kept from the file
  Scene fresh;
  EXPECT_THROW(clrender::apply_scene_values(fresh, {{"eye", {"1", "2", "3"}}}, "", "--"),
               InputError);
}

TEST(Scene, TransferFunctionDefaultsForTheField) {
  const Scene coulomb;
  const clrender::Volume v =
      clrender::load_volume(clrender::parse_scene(R"({"volume": "builtin:coulomb:16"})", "c", ""));
  // Figure 1(c): a blue and a red isosurface over a haze.
  EXPECT_EQ(clrender::load_transfer_function(coulomb, v).isosurfaces().size(), 2u);
  const Scene isos = clrender::parse_scene(R"({"iso": ["3:0.5:#ffffff"]})", "i", "");
  const clrender::TransferFunction only = clrender::load_transfer_function(isos, v);
  ASSERT_EQ(only.isosurfaces().size(), 1u);
  EXPECT_EQ(only.attenuation(0.5), 0.0);
  const Scene sphere = clrender::parse_scene(R"({"volume": "builtin:sphere:8"})", "s", "");
  const clrender::Volume sv = clrender::load_volume(sphere);
  EXPECT_TRUE(clrender::load_transfer_function(sphere, sv).isosurfaces().empty());
  EXPECT_EQ(sv.dims(), glm::ivec3(8));
}

TEST(Scene, TurntableTurnsTheOrbitOrTheExplicitEye) {
  clrender::Camera orbit;
  orbit.azimuth_deg = 10.0;
  EXPECT_DOUBLE_EQ(clrender::turntable_camera(orbit, 1, 4).azimuth_deg, 100.0);
  clrender::Camera eye;
  eye.explicit_eye = true;
  eye.eye = {3, 1, 0};
  eye.look_at = {0, 1, 0};
  const glm::dvec3 half = clrender::turntable_camera(eye, 2, 4).eye;
  EXPECT_NEAR(half.x, -3.0, 1e-12);
  EXPECT_NEAR(half.y, 1.0, 1e-12);
  EXPECT_NEAR(half.z, 0.0, 1e-12);
}

// The keys that take one of a few values list them (the viewer's menus and
// the help come from the list), and the list is the parser's: every choice
// is accepted and reads back as itself, and a value not in it is refused.
TEST(Scene, EveryKeyChoiceIsAcceptedAndReadsBackAndOthersAreRefused) {
  std::set<std::string> with_choices;
  for (const clrender::SceneKey& k : clrender::scene_keys()) {
    if (k.choices.empty()) continue;
    with_choices.insert(k.name);
    for (const std::string& choice : k.choices) {
      Scene s;
      ASSERT_NO_THROW(clrender::apply_scene_values(s, {{k.name, {choice}}})) << k.name << " " << choice;
      // Read back as itself, or not written where it is the default "off".
      const std::string text = clrender::scene_value_text(s, k.name);
      if (text.empty()) {
        EXPECT_EQ(clrender::scene_to_json(s), clrender::scene_to_json(Scene{})) << k.name;
      } else {
        EXPECT_EQ(text, choice) << k.name;
      }
      if (k.name != "tf-preset") {
        EXPECT_NE(k.help.find(choice), std::string::npos) << k.name;
      }
    }
    if (k.name == "tf-preset" || k.name == "device-type") continue;  // checked when used
    Scene s;
    EXPECT_THROW(clrender::apply_scene_values(s, {{k.name, {"no-such-" + k.name}}}), InputError)
        << k.name;
  }
  const std::set<std::string> expected = {
      "raw-type", "raw-endian", "tf-preset",   "integral",     "blend",      "classification",
      "field",    "silhouette", "shading",     "voxel-layout", "projection", "device-type"};
  EXPECT_EQ(with_choices, expected);
  // The presets are the built-in ones, in their order.
  for (const clrender::SceneKey& k : clrender::scene_keys()) {
    if (k.name != "tf-preset") continue;
    std::vector<std::string> names;
    for (const clrender::PresetInfo& p : clrender::builtin_presets()) names.push_back(p.name);
    EXPECT_EQ(k.choices, names);
  }
}
