// The clrender command: bad input gets one clear line and a non-zero exit,
// and never leaves an output file behind.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <clrender/io.hpp>
#include <clrender/scene.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Result {
  int exit_code;
  std::string stderr_text;
};

// `env`: "NAME=VALUE ..." for the command's environment.
Result run_cli(const std::string& args, const std::string& env = "") {
  const fs::path err =
      fs::temp_directory_path() / ("clrender_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(CLRENDER_CLI_PATH) +
                          " " + args + " >/dev/null 2>" + err.string();
  const int status = std::system(cmd.c_str());
  std::ifstream in(err);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(err);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("clrender_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

void expect_one_line_error(const Result& r, const std::string& must_contain) {
  EXPECT_NE(r.exit_code, 0);
  ASSERT_FALSE(r.stderr_text.empty());
  EXPECT_EQ(r.stderr_text.find('\n'), r.stderr_text.size() - 1) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find(must_contain), std::string::npos) << r.stderr_text;
}

}  // namespace

TEST_F(Cli, RendersTheDefaultSceneToPngAndExr) {
  for (const char* name : {"a.png", "a.exr"}) {
    const Result r = run_cli("--size 32x24 -o " + out(name));
    EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
    EXPECT_TRUE(fs::exists(out(name)));
  }
}

TEST_F(Cli, FramesPrintsTimingJson) {
  const std::string json = out("t.json");
  const std::string cmd = std::string(CLRENDER_CLI_PATH) + " --size 16x16 --frames 2 > " + json;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(json);
  std::string line;
  std::getline(in, line);
  for (const char* key : {"\"frames\"", "\"render_ms_median\"", "\"render_ms_min\"", "\"samples\"",
                          "\"msamples_per_s\"", "\"device\""}) {
    EXPECT_NE(line.find(key), std::string::npos) << key << " missing from " << line;
  }
}

TEST_F(Cli, UnknownFlag) {
  expect_one_line_error(run_cli("--no-such-flag -o " + out("x.png")), "no-such-flag");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, MissingVolumeFile) {
  expect_one_line_error(run_cli("--volume /nonexistent/v.nrrd -o " + out("x.png")), "v.nrrd");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, MissingTransferFunctionFile) {
  expect_one_line_error(run_cli("--tf /nonexistent/tf.json -o " + out("x.png")), "tf.json");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, BadValues) {
  expect_one_line_error(run_cli("--integral magic -o " + out("x.png")), "magic");
  expect_one_line_error(run_cli("--size 12by4 -o " + out("x.png")), "12by4");
  expect_one_line_error(run_cli("--volume builtin:teapot -o " + out("x.png")), "teapot");
  expect_one_line_error(run_cli("--volume builtin:ramp:x7 -o " + out("x.png")), "x7");
  expect_one_line_error(run_cli("--step -1 -o " + out("x.png")), "step");
  expect_one_line_error(run_cli("--zoom 0 -o " + out("x.png")), "zoom");
  expect_one_line_error(run_cli("--background 2,0,0 -o " + out("x.png")), "background");
  expect_one_line_error(run_cli("--spacing-scale -3 -o " + out("x.png")), "scale");
  expect_one_line_error(run_cli("--eye 1,2 -o " + out("x.png")), "eye");
  expect_one_line_error(run_cli("--device no-such-device -o " + out("x.png")), "no-such-device");
  expect_one_line_error(run_cli("--device-type fpga -o " + out("x.png")),
                        "device-type: device type 'fpga' is not one of cpu, gpu");
  expect_one_line_error(run_cli("-o " + out("x.png"), "CLRENDER_DEVICE_TYPE=fpga"),
                        "CLRENDER_DEVICE_TYPE: device type 'fpga'");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, PrintsTheReadersWarningsOnStderrAndRenders) {
  // The library hands warnings to a log sink; the CLI prints them as
  // "PATH: warning: ..." lines, one per warning.
  const std::string path = out("w.nrrd");
  std::ofstream(path, std::ios::binary)
      << "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
         "spacings: 1 nan 1\n\n"
      << std::string(8, '\x40') << "tail";
  const Result r = run_cli("--volume " + path + " --size 8x8 -o " + out("w.png"));
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(r.stderr_text, path + ": warning: spacings: axis 1 is nan (unknown); using 1\n" + path +
                               ": warning: 4 bytes after the voxel data are ignored\n");
  EXPECT_TRUE(fs::exists(out("w.png")));
}

TEST_F(Cli, UnsupportedOrUnwritableOutput) {
  expect_one_line_error(run_cli("--size 8x8 -o " + out("x.bmpx")), "x.bmpx");
  expect_one_line_error(run_cli("--size 8x8 -o " + out("no/such/dir/x.png")), "x.png");
}

TEST_F(Cli, ListDevicesNamesAtLeastOneDevice) {
  const std::string txt = out("devices.txt");
  ASSERT_EQ(std::system((std::string(CLRENDER_CLI_PATH) + " --list-devices > " + txt).c_str()), 0);
  std::ifstream in(txt);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find(" / "), std::string::npos) << all;
}

TEST_F(Cli, IsosurfacesFromFlags) {
  const Result ok =
      run_cli("--size 16x16 --iso 5:0.5:#ff0000 --iso 2.4:1:0.1,0.2,1 -o " + out("i.png"));
  EXPECT_EQ(ok.exit_code, 0) << ok.stderr_text;
  EXPECT_TRUE(fs::exists(out("i.png")));
  const Result std_ok =
      run_cli("--size 16x16 --integral standard --iso 5:0.5:#ff0000 -o " + out("s.png"));
  EXPECT_EQ(std_ok.exit_code, 0) << std_ok.stderr_text;
  expect_one_line_error(run_cli("--iso 5:1.5:#ff0000 -o " + out("x.png")), "1.5");
  expect_one_line_error(run_cli("--iso 5:-0.1:#ff0000 -o " + out("x.png")), "outside [0, 1]");
  expect_one_line_error(run_cli("--iso 5:0.5 -o " + out("x.png")), "VALUE:OPACITY:COLOR");
  expect_one_line_error(run_cli("--iso five:0.5:#ff0000 -o " + out("x.png")), "five");
  expect_one_line_error(run_cli("--iso 5:0.5:#ff00 -o " + out("x.png")), "#ff00");
  expect_one_line_error(run_cli("--table-size 1 -o " + out("x.png")), "table size");
  expect_one_line_error(run_cli("--classification pre -o " + out("x.png")), "pre");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, IsosurfacesFromTheTransferFunctionFile) {
  const std::string tf = out("tf.json");
  std::ofstream(tf) << R"({"colors": [[0, 1, 1, 1]], "attenuation": [[0, 0]],
      "isosurfaces": [{"value": 5, "opacity": 0.4, "color": "#3366ff"}]})";
  const Result r = run_cli("--size 16x16 --tf " + tf + " -o " + out("t.exr"));
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_TRUE(fs::exists(out("t.exr")));
  std::ofstream(out("bad.json")) << R"({"colors": [[0, 1, 1, 1]], "attenuation": [[0, 0]],
      "isosurfaces": [{"value": 5, "opacity": 2, "color": "#3366ff"}]})";
  expect_one_line_error(run_cli("--tf " + out("bad.json") + " -o " + out("x.png")), "opacity");
}

TEST_F(Cli, ShadingSilhouettesAndLights) {
  const Result ok = run_cli(
      "--size 16x16 --shading transmissive --silhouette exact --light "
      "0,0,1 --light -1,0.5,-1:#ffddaa:0.7:world --ambient 0.1 --specular "
      "1,1,1 --shininess 16 -o " +
      out("s.png"));
  EXPECT_EQ(ok.exit_code, 0) << ok.stderr_text;
  expect_one_line_error(run_cli("--shading gouraud -o " + out("x.png")), "gouraud");
  expect_one_line_error(run_cli("--silhouette on -o " + out("x.png")), "'on'");
  expect_one_line_error(run_cli("--light 0,0 -o " + out("x.png")), "DX,DY,DZ");
  expect_one_line_error(run_cli("--light 0,0,0 -o " + out("x.png")), "non-zero");
  expect_one_line_error(run_cli("--light 0,0,1:bright -o " + out("x.png")), "bright");
  expect_one_line_error(run_cli("--silhouette exact --integral standard -o " + out("x.png")),
                        "scale-invariant");
  expect_one_line_error(run_cli("--specular 2,0,0 -o " + out("x.png")), "specular");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
}  // namespace

TEST_F(Cli, SceneFileEqualsItsFlagsAndFlagsOverrideIt) {
  std::ofstream(out("tf.json"))
      << R"({"colors": [[0, 0.2, 0.4, 1]], "attenuation": [[0, 0], [0.5, 2], [1, 0]]})";
  std::ofstream(out("scene.json")) << R"({
    "volume": "builtin:marschner-lobb:24", "tf": "tf.json", "size": "12x10",
    "iso": ["0.5:0.3:#ff8800"], "shading": "transmissive", "silhouette": "exact",
    "light": ["0.3,0.4,1", "-0.2,0.1,-1:0.8:camera"], "azimuth": 30, "ambient": 0.1})";
  // Relative paths in the scene are relative to the scene file, not to the
  // working directory of the command.
  ASSERT_EQ(run_cli("--scene " + out("scene.json") + " -o " + out("a.png")).exit_code, 0);
  const Result flags =
      run_cli("--volume builtin:marschner-lobb:24 --tf " + out("tf.json") +
              " --size 12x10 --iso 0.5:0.3:#ff8800 --shading transmissive "
              "--silhouette exact --light 0.3,0.4,1 --light -0.2,0.1,-1:0.8:camera "
              "--azimuth 30 --ambient 0.1 -o " +
              out("b.png"));
  ASSERT_EQ(flags.exit_code, 0) << flags.stderr_text;
  EXPECT_EQ(slurp(out("a.png")), slurp(out("b.png")));

  // A flag overrides the file; --save-scene writes everything back.
  ASSERT_EQ(run_cli("--scene " + out("scene.json") + " --azimuth 60 --save-scene " +
                    out("saved.json") + " -o " + out("c.png"))
                .exit_code,
            0);
  const nlohmann::json saved = nlohmann::json::parse(slurp(out("saved.json")));
  EXPECT_EQ(saved.at("azimuth"), 60.0);
  EXPECT_EQ(saved.at("size"), "12x10");
  EXPECT_EQ(saved.at("light").size(), 2u);
  EXPECT_EQ(saved.at("iso").at(0), "0.5:0.3:#ff8800");
  // The saved scene alone reproduces the render.
  ASSERT_EQ(run_cli("--scene " + out("saved.json") + " -o " + out("d.png")).exit_code, 0);
  EXPECT_EQ(slurp(out("c.png")), slurp(out("d.png")));
  EXPECT_NE(slurp(out("a.png")), slurp(out("c.png")));
}

TEST_F(Cli, BadSceneFiles) {
  std::ofstream(out("broken.json")) << R"({"volume": "builtin:ramp", )";
  expect_one_line_error(run_cli("--scene " + out("broken.json") + " -o " + out("x.png")),
                        "broken.json");
  std::ofstream(out("typo.json")) << R"({"azimut": 30})";
  expect_one_line_error(run_cli("--scene " + out("typo.json") + " -o " + out("x.png")), "azimut");
  std::ofstream(out("nested.json")) << R"({"camera": {"azimuth": 30}})";
  expect_one_line_error(run_cli("--scene " + out("nested.json") + " -o " + out("x.png")), "camera");
  expect_one_line_error(run_cli("--scene " + out("missing.json") + " -o " + out("x.png")),
                        "missing.json");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, EveryGalleryScenePasses) {
  // The figures' scene files must keep rendering as the flags evolve.
  int scenes = 0;
  for (const auto& entry :
       fs::directory_iterator(fs::path(CLRENDER_SOURCE_DIR) / "tools/gallery/scenes")) {
    if (entry.path().filename().string().rfind("fig", 0) != 0) continue;
    const Result r =
        run_cli("--scene " + entry.path().string() + " --size 12x12 -o " + out("g.png"));
    EXPECT_EQ(r.exit_code, 0) << entry.path() << ": " << r.stderr_text;
    ++scenes;
  }
  EXPECT_GE(scenes, 20);
}

// The gallery's row on a real scan (blend modes, clipping, a crop box):
// when the sample data is there (tools/fetch_sample_data.sh, as CI does).
TEST_F(Cli, GalleryRowScenesPass) {
  const fs::path scenes = fs::path(CLRENDER_SOURCE_DIR) / "tools/gallery/scenes";
  if (!fs::exists(fs::path(CLRENDER_SOURCE_DIR) / "data/ch2.nii.gz")) {
    GTEST_SKIP() << "data/ch2.nii.gz absent (bash tools/fetch_sample_data.sh)";
  }
  int rendered = 0;
  for (const auto& entry : fs::directory_iterator(scenes)) {
    if (entry.path().filename().string().rfind("row", 0) != 0) continue;
    const Result r = run_cli("--scene " + entry.path().string() + " --size 16x16 -o " + out("g.exr"));
    EXPECT_EQ(r.exit_code, 0) << entry.path() << ": " << r.stderr_text;
    ++rendered;
  }
  EXPECT_EQ(rendered, 4);
}

TEST_F(Cli, SliceView) {
  const Result ok = run_cli("--slice y:0.3 --isolines 8 --size 32x24 -o " + out("s.png"));
  EXPECT_EQ(ok.exit_code, 0) << ok.stderr_text;
  EXPECT_TRUE(fs::exists(out("s.png")));
  expect_one_line_error(run_cli("--slice w:0.5 -o " + out("x.png")), "AXIS");
  expect_one_line_error(run_cli("--slice z:2 -o " + out("x.png")), "position");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

// --- Volume formats and transfer-function presets --------------------------

TEST_F(Cli, RawVolumesAndPresets) {
  // 4x3x2 big-endian uint16, a ramp along x.
  std::string bytes;
  for (int n = 0; n < 24; ++n) bytes += {char(0), char(n % 4 * 60)};
  const std::string raw = out("v.raw");
  std::ofstream(raw, std::ios::binary) << bytes;
  const std::string flags =
      "--volume " + raw + " --raw-dims 4,3,2 --raw-type uint16 --raw-endian big";
  Result r = run_cli(flags + " --tf-preset mri --size 16x16 -o " + out("a.png"));
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_TRUE(fs::exists(out("a.png")));

  const std::string presets = out("pv.json");
  std::ofstream(presets) << R"([{"Name": "A", "RGBPoints": [0, 1, 0, 0,  1, 1, 1, 0]},
                                {"Name": "B", "RGBPoints": [0, 0, 0, 1,  1, 0, 1, 1]}])";
  r = run_cli(flags + " --tf " + presets + "#B --size 16x16 -o " + out("b.png"));
  EXPECT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(std::system((std::string(CLRENDER_CLI_PATH) + " --list-presets >/dev/null").c_str()),
            0);

  expect_one_line_error(run_cli(flags + " --tf " + presets + " -o " + out("x.png")),
                        "holds 2 presets");
  expect_one_line_error(run_cli(flags + " --tf-preset pet -o " + out("x.png")),
                        "ct-skin, ct-bone, mri");
  expect_one_line_error(
      run_cli(flags + " --tf " + presets + "#A --tf-preset mri -o " + out("x.png")), "not both");
  expect_one_line_error(
      run_cli("--volume " + raw + " --raw-dims 4,3,3 --raw-type uint16 -o " + out("x.png")),
      "needs exactly 72");
  expect_one_line_error(run_cli(flags + " --raw-type short -o " + out("x.png")), "--raw-type");
  expect_one_line_error(run_cli(flags + " --raw-endian middle -o " + out("x.png")), "--raw-endian");
  expect_one_line_error(run_cli("--volume " + raw + " --raw-spacing 1,1,1 -o " + out("x.png")),
                        "--raw-spacing needs --raw-dims");
  expect_one_line_error(run_cli("--volume " + raw + " -o " + out("x.png")), "--raw-dims");
  EXPECT_FALSE(fs::exists(out("x.png")));
}
// Scene files, image metadata and turntables (issue 8, items 4 to 6).
namespace {

struct Stored {
  std::vector<float> pixels;  // as stored: floats for EXR/TIFF, bytes / 255 for PNG
  std::string description;    // ImageDescription
  int subimages = 0;
};

Stored read_stored(const std::string& path) {
  Stored s;
  auto in = OIIO::ImageInput::open(path);
  EXPECT_TRUE(in) << path << ": " << OIIO::geterror();
  if (!in) return s;
  const OIIO::ImageSpec spec = in->spec();
  s.description = spec.get_string_attribute("ImageDescription");
  s.pixels.resize(std::size_t(spec.width) * spec.height * spec.nchannels);
  EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, s.pixels.data()));
  while (in->seek_subimage(s.subimages, 0)) ++s.subimages;
  return s;
}

// Runs the command in `dir`, so relative paths are relative to it.
int run_in(const fs::path& dir, const std::string& args) {
  const std::string cmd =
      "cd '" + dir.string() + "' && " + CLRENDER_CLI_PATH + " " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_F(Cli, SavedSceneReproducesTheRenderExactlyFromAnotherFolder) {
  fs::create_directories(dir_ / "data");
  fs::create_directories(dir_ / "scenes");
  std::ofstream(dir_ / "data/tf.json")
      << R"({"colors": [[0, 0.2, 0.4, 1], [1, 1, 0.5, 0]], "attenuation": [[0, 0], [0.6, 3], [1, 0]]})";
  // Paths relative to the working directory, the scene saved elsewhere.
  ASSERT_EQ(run_in(dir_,
                   "--volume builtin:hydrogen:20 --tf data/tf.json --iso 0.3:0.4:#33ff66 "
                   "--shading phong --light 0.2,0.5,1:0.8 --azimuth 37.25 --elevation -12.5 "
                   "--step 0.37 --size 20x16 --save-scene scenes/saved.json -o a.exr"),
            0);
  const nlohmann::json saved = nlohmann::json::parse(slurp(out("scenes/saved.json")));
  EXPECT_EQ(saved.at("tf"), "../data/tf.json");  // relative to the scene file
  for (const char* key : {"volume", "tf", "iso", "light", "azimuth", "size", "output", "shading"}) {
    EXPECT_TRUE(saved.contains(key)) << key;
  }
  // From another working directory, the scene alone.
  ASSERT_EQ(run_in(fs::temp_directory_path(),
                   "--scene " + out("scenes/saved.json") + " -o " + out("b.exr")),
            0);
  const Stored a = read_stored(out("a.exr")), b = read_stored(out("b.exr"));
  ASSERT_FALSE(a.pixels.empty());
  EXPECT_EQ(a.pixels, b.pixels);  // bit-identical floats
  EXPECT_GT(*std::max_element(a.pixels.begin(), a.pixels.end()), 0.05f);

  // The same transfer function inline makes the scene one self-contained file.
  nlohmann::json inline_scene = saved;
  inline_scene["tf"] = nlohmann::json::parse(slurp(out("data/tf.json")));
  std::ofstream(out("inline.json")) << inline_scene.dump(2);
  ASSERT_EQ(run_cli("--scene " + out("inline.json") + " -o " + out("c.exr")).exit_code, 0);
  EXPECT_EQ(read_stored(out("c.exr")).pixels, a.pixels);
  // ...and --save-scene writes it back inline.
  ASSERT_EQ(run_cli("--scene " + out("inline.json") + " --save-scene " + out("again.json") +
                    " -o " + out("d.exr"))
                .exit_code,
            0);
  EXPECT_TRUE(nlohmann::json::parse(slurp(out("again.json"))).at("tf").is_object());
}

TEST_F(Cli, ImageMetadataHoldsTheSceneThatRendersItAgain) {
  for (const char* name : {"m.png", "m.tif"}) {
    ASSERT_EQ(run_cli("--volume builtin:sphere:16 --iso 0.5:0.6:#ff8800 --azimuth 20 --size 16x12 "
                      "-o " +
                      out(name))
                  .exit_code,
              0);
    const Stored m = read_stored(out(name));
    const nlohmann::json scene = nlohmann::json::parse(m.description);
    EXPECT_EQ(scene.at("volume"), "builtin:sphere:16");
    EXPECT_EQ(scene.at("azimuth"), 20);
    EXPECT_FALSE(scene.contains("output"));  // the file's own name is not a setting
    // --scene IMAGE reads the scene from the metadata.
    const std::string again = std::string("again") + fs::path(name).extension().string();
    ASSERT_EQ(run_cli("--scene " + out(name) + " -o " + out(again)).exit_code, 0);
    EXPECT_EQ(read_stored(out(again)).pixels, m.pixels) << name;
  }
  clrender::write_image(out("bare.png"), clrender::Image(2, 2));  // no scene recorded
  expect_one_line_error(run_cli("--scene " + out("bare.png") + " -o " + out("x.png")),
                        "records no clrender scene");
  expect_one_line_error(run_cli("--scene " + out("missing.png") + " -o " + out("x.png")),
                        "missing.png");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, TurntableWritesNumberedFramesAndAnAnimatedGif) {
  const std::string common = "--volume builtin:coulomb:24 --size 32x32 --azimuth 10 ";
  const Result r = run_cli(common + "--turntable 4 -o " + out("t.png"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_EQ(r.stderr_text, "");  // not a terminal: no progress bar
  std::vector<Stored> frames;
  for (int i = 0; i < 4; ++i) {
    const std::string name = out("t_000" + std::to_string(i) + ".png");
    ASSERT_TRUE(fs::exists(name)) << name;
    frames.push_back(read_stored(name));
    const nlohmann::json scene = nlohmann::json::parse(frames.back().description);
    EXPECT_EQ(scene.at("azimuth"), 10 + 90 * i);
    EXPECT_FALSE(scene.contains("turntable"));
  }
  EXPECT_FALSE(fs::exists(out("t_0004.png")));
  EXPECT_NE(frames[0].pixels, frames[1].pixels);
  // Frame 1 is the render 90 degrees on.
  ASSERT_EQ(run_cli("--volume builtin:coulomb:24 --size 32x32 --azimuth 100 -o " + out("p.png"))
                .exit_code,
            0);
  EXPECT_EQ(read_stored(out("p.png")).pixels, frames[1].pixels);
  EXPECT_EQ(read_stored(out("t.gif")).subimages, 4);

  // -o NAME.gif: the animation alone.
  ASSERT_EQ(run_cli(common + "--turntable 3 --fps 5 -o " + out("spin.gif")).exit_code, 0);
  EXPECT_EQ(read_stored(out("spin.gif")).subimages, 3);
  EXPECT_FALSE(fs::exists(out("spin_0000.gif")));
}

TEST_F(Cli, TurntableTurnsAnExplicitEyeAboutTheUpAxis) {
  ASSERT_EQ(run_cli("--volume builtin:ramp:8 --iso 0.5:0.5:#ffffff --size 12x12 --eye 3,1,0 "
                    "--look-at 0,1,0 --turntable 4 -o " +
                    out("e.exr"))
                .exit_code,
            0);
  const Stored half = read_stored(out("e_0002.exr"));
  const nlohmann::json eye = nlohmann::json::parse(half.description).at("eye");
  EXPECT_NEAR(eye[0].get<double>(), -3.0, 1e-12);
  EXPECT_NEAR(eye[1].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(eye[2].get<double>(), 0.0, 1e-12);
  // The frame's recorded scene renders it again exactly.
  std::ofstream(out("frame2.json")) << half.description;
  ASSERT_EQ(run_cli("--scene " + out("frame2.json") + " -o " + out("f.exr")).exit_code, 0);
  EXPECT_EQ(read_stored(out("f.exr")).pixels, half.pixels);
}

TEST_F(Cli, TurntableProgressOnlyOnATerminal) {
  if (std::system("command -v script >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "util-linux 'script' (for a pseudo-terminal) is not installed";
  }
  // `script` runs the command on a pseudo-terminal and copies what it prints.
  const auto on_terminal = [&](const std::string& extra) {
    const std::string log = out("tty.txt");
    const std::string cmd = "script -qec \"" + std::string(CLRENDER_CLI_PATH) +
                            " --volume builtin:ramp:8 --size 8x8 --turntable 3 " + extra + " -o " +
                            out("q.png") + "\" /dev/null > " + log + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return slurp(log);
  };
  const std::string shown = on_terminal("");
  EXPECT_NE(shown.find("3/3"), std::string::npos) << shown;
  const std::string quiet = on_terminal("--quiet");
  EXPECT_EQ(quiet.find("turntable"), std::string::npos) << quiet;
}

TEST_F(Cli, BadTurntables) {
  expect_one_line_error(run_cli("--turntable 4 --frames 2 -o " + out("x.png")), "--turntable");
  expect_one_line_error(run_cli("--turntable 4 --slice z -o " + out("x.png")), "--turntable");
  expect_one_line_error(run_cli("--turntable -2 -o " + out("x.png")), "turntable");
  expect_one_line_error(run_cli("--turntable 2 --fps 0 --size 8x8 -o " + out("x.png")),
                        "frame rate");
  expect_one_line_error(run_cli("--turntable 2 --size 8x8 -o " + out("no/dir/x.png")), "x_0000");
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(Cli, NonFiniteAndAbsurdValues) {
  const std::string o = " -o " + out("x.png");
  expect_one_line_error(run_cli("--size 100000x100000" + o), "100000x100000");
  expect_one_line_error(run_cli("--volume builtin:ramp:100000" + o), "100000");
  expect_one_line_error(run_cli("--table-size 100000" + o), "table size");
  expect_one_line_error(run_cli("--step nan" + o), "step");
  expect_one_line_error(run_cli("--azimuth inf" + o), "azimuth");
  expect_one_line_error(run_cli("--zoom nan" + o), "zoom");
  expect_one_line_error(run_cli("--ambient -inf" + o), "ambient");
  expect_one_line_error(run_cli("--termination 0" + o), "termination");
  expect_one_line_error(run_cli("--iso nan:0.5:#ffffff" + o), "nan");
  expect_one_line_error(run_cli("--iso 0.5:1.5:#ffffff" + o), "opacity");
  expect_one_line_error(run_cli("--iso 0.5:0.5:2,0,0" + o), "colour");
  expect_one_line_error(run_cli("--light 0,0,0" + o), "light");
  expect_one_line_error(run_cli("--eye nan,0,0 --look-at 0,0,0" + o), "finite");
  expect_one_line_error(run_cli("--frames -1" + o), "frames");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, MalformedInputFiles) {
  const std::string o = " -o " + out("x.png");
  std::ofstream(out("empty.nrrd")).close();
  expect_one_line_error(run_cli("--volume " + out("empty.nrrd") + o), "empty.nrrd: cannot read");
  fs::create_directory(out("folder.nrrd"));
  expect_one_line_error(run_cli("--volume " + out("folder.nrrd") + o), "directory");
  std::ofstream(out("short.nrrd"), std::ios::binary)
      << "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 3 2 2\nencoding: raw\nendian: little\n\nab";
  expect_one_line_error(run_cli("--volume " + out("short.nrrd") + o), "truncated");
  std::ofstream(out("trailing.json")) << R"({"colors": [[0, 1, 1, 1]], "attenuation": [[0, 1]]} x)";
  expect_one_line_error(run_cli("--tf " + out("trailing.json") + o), "trailing.json: invalid JSON");
  std::ofstream(out("tau.json")) << R"({"colors": [[0, 1, 1, 1]], "attenuation": [[0, -1]]})";
  expect_one_line_error(run_cli("--tf " + out("tau.json") + o), "attenuation[0].tau");
  fs::create_directory(out("folder.json"));
  expect_one_line_error(run_cli("--tf " + out("folder.json") + o), "directory");
  std::ofstream(out("empty.json")).close();
  expect_one_line_error(run_cli("--tf " + out("empty.json") + o), "empty");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, MalformedSceneFiles) {
  const std::string o = " -o " + out("x.png");
  std::ofstream(out("empty.json")).close();
  expect_one_line_error(run_cli("--scene " + out("empty.json") + o), "empty.json");
  std::ofstream(out("trailing.json")) << R"({"azimuth": 30} {"zoom": 2})";
  expect_one_line_error(run_cli("--scene " + out("trailing.json") + o), "trailing.json");
  std::ofstream(out("nan.json")) << R"({"step": "nan"})";
  expect_one_line_error(run_cli("--scene " + out("nan.json") + o), "step");
  std::ofstream(out("huge.json")) << R"({"azimuth": 1e999})";
  expect_one_line_error(run_cli("--scene " + out("huge.json") + o), "huge.json");
  std::ofstream(out("eye.json")) << R"({"eye": [1, 2]})";
  expect_one_line_error(run_cli("--scene " + out("eye.json") + o), "eye");
  fs::create_directory(out("folder.json"));
  expect_one_line_error(run_cli("--scene " + out("folder.json") + o), "folder.json");
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(Cli, DeviceFaultsAreOneClearMessage) {
  // No matching device: the message lists the devices there are.
  const Result r = run_cli("--size 8x8 -o " + out("x.png"), "CLRENDER_DEVICE=nonexistent");
  expect_one_line_error(r, "no OpenCL device matches name 'nonexistent'");
  EXPECT_NE(r.stderr_text.find("available: ["), std::string::npos) << r.stderr_text;
  // A kernel that does not build: the compiler's log is shown, and a good
  // output file from before is left as it was.
  ASSERT_EQ(run_cli("--size 8x8 -o " + out("x.png")).exit_code, 0);
  std::ifstream before_in(out("x.png"), std::ios::binary);
  const std::string before((std::istreambuf_iterator<char>(before_in)), {});
  const Result b = run_cli("--size 8x8 --azimuth 10 -o " + out("x.png"),
                           "CLRENDER_CL_OPTIONS=-D__kernel=not_a_type");
  EXPECT_NE(b.exit_code, 0);
  EXPECT_NE(b.stderr_text.find("clBuildProgram failed for "), std::string::npos) << b.stderr_text;
  EXPECT_NE(b.stderr_text.find("not_a_type"), std::string::npos) << b.stderr_text;
  std::ifstream after_in(out("x.png"), std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(after_in)), {}), before);
}

TEST_F(Cli, UnwritableOutputsFailBeforeRenderingAndLeaveNothing) {
  // Checked before the volume is even rendered: no kernel is built (a build
  // would fail here), and no temporary is left behind.
  const Result r = run_cli("-o " + out("missing/x.png"), "CLRENDER_CL_OPTIONS=-D__kernel=broken");
  expect_one_line_error(r, "x.png");
  EXPECT_EQ(r.stderr_text.find("clBuildProgram"), std::string::npos) << r.stderr_text;
  expect_one_line_error(
      run_cli("--size 8x8 --save-scene " + out("missing/s.json") + " -o " + out("y.png")),
      "save-scene");
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file();
  EXPECT_EQ(files, 0u);
}

TEST_F(Cli, SaveSceneWithoutFlagsWritesTheDefaultScene) {
  // The CLI's defaults are a default Scene's, and --save-scene writes it as
  // the library does.
  ASSERT_EQ(run_in(dir_, "--save-scene s.json --quiet"), 0);
  EXPECT_EQ(slurp(out("s.json")), clrender::scene_to_json(clrender::Scene{}));
  EXPECT_TRUE(fs::exists(out("clrender.png")));
}

TEST_F(Cli, BlendUnknownModeIsOneLineAndNoFile) {
  expect_one_line_error(run_cli("--blend foo -o " + out("x.exr")), "--blend: 'foo'");
  EXPECT_FALSE(fs::exists(out("x.exr")));
  expect_one_line_error(run_cli("--blend max --shading phong -o " + out("x.exr")), "blend max");
  EXPECT_FALSE(fs::exists(out("x.exr")));
}

// --blend max to EXR: a fifth float channel `value` holding the maximum in
// data units, NaN with alpha 0 where the ray misses; PNG keeps four channels.
TEST_F(Cli, BlendMaxExrHasValueChannel) {
  const Result r = run_cli("--volume builtin:ramp --blend max --size 24x24 -o " + out("m.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(out("m.exr"));
  ASSERT_TRUE(in);
  const OIIO::ImageSpec spec = in->spec();
  ASSERT_EQ(spec.nchannels, 6);  // R, G, B, A, Z, value
  std::vector<std::string> names(spec.channelnames.begin(), spec.channelnames.end());
  const int value = int(std::find(names.begin(), names.end(), "value") - names.begin());
  const int alpha = int(std::find(names.begin(), names.end(), "A") - names.begin());
  ASSERT_LT(value, 6);
  ASSERT_LT(alpha, 6);
  std::vector<float> px(std::size_t(spec.width) * spec.height * 6);
  ASSERT_TRUE(in->read_image(0, 0, 0, 6, OIIO::TypeDesc::FLOAT, px.data()));
  int misses = 0, hits = 0;
  for (std::size_t i = 0; i < px.size() / 6; ++i) {
    const float v = px[i * 6 + value], a = px[i * 6 + alpha];
    if (std::isnan(v)) {
      EXPECT_EQ(a, 0.0f);
      ++misses;
    } else {
      EXPECT_GE(v, 0.0f);  // the ramp's values lie in [0, 1]
      EXPECT_LE(v, 1.0f + 1e-6f);
      ++hits;
    }
  }
  EXPECT_GT(misses, 0);  // the perspective view leaves corners empty
  EXPECT_GT(hits, 100);
  ASSERT_EQ(run_cli("--volume builtin:ramp --blend max --size 24x24 -o " + out("m.png")).exit_code,
            0);
  std::unique_ptr<OIIO::ImageInput> png = OIIO::ImageInput::open(out("m.png"));
  ASSERT_TRUE(png);
  EXPECT_EQ(png->spec().nchannels, 4);
}

// Bad clipping, crop and depth values: one line naming the flag and what is
// wrong, a non-zero exit, no output file.
TEST_F(Cli, BadClippingCropAndDepthThreshold) {
  const std::string o = " -o " + out("x.exr");
  expect_one_line_error(run_cli("--clip 0,0,0,1" + o), "--clip: '0,0,0,1' has a zero normal");
  expect_one_line_error(run_cli("--clip 1,0,0" + o), "--clip: '1,0,0' is not NX,NY,NZ,D");
  expect_one_line_error(run_cli("--clip 1,0,nan,0" + o), "--clip: '1,0,nan,0'");
  expect_one_line_error(run_cli("--clip 1,0,0,inf" + o), "--clip: '1,0,0,inf'");
  std::string seven;
  for (int i = 0; i < 7; ++i) seven += " --clip 1,0,0," + std::to_string(i);
  expect_one_line_error(run_cli(seven + o), "--clip: 7 planes, at most 6");
  expect_one_line_error(run_cli("--crop 1,0,0,1,0,1" + o), "--crop: '1,0,0,1,0,1' has X0 >= X1");
  expect_one_line_error(run_cli("--crop 0,1,0,1,0.5,0.5" + o), "has Z0 >= Z1");
  expect_one_line_error(run_cli("--crop 0,1,0,1" + o), "is not X0,X1,Y0,Y1,Z0,Z1");
  expect_one_line_error(run_cli("--depth-threshold 0" + o), "depth threshold must be in (0, 1]");
  expect_one_line_error(run_cli("--depth-threshold 1.5" + o), "depth threshold");
  expect_one_line_error(run_cli("--depth-threshold nan" + o), "depth-threshold");
  EXPECT_FALSE(fs::exists(out("x.exr")));
  // The scene format refuses the same values, naming the file and key.
  const std::string scene = out("bad.json");
  std::ofstream(scene) << R"({"clip": ["0,0,0,1"]})";
  expect_one_line_error(run_cli("--scene " + scene + o), "bad.json");
  std::ofstream(scene) << R"({"crop": "0,1,0,1,0,1", "clip": "1,0,0,0"})";
  EXPECT_EQ(run_cli("--scene " + scene + " --size 8x8" + o).exit_code, 0) << "a single plane";
  fs::remove(out("x.exr"));
  std::ofstream(scene) << R"({"depth-threshold": -1})";
  expect_one_line_error(run_cli("--scene " + scene + o), "depth threshold");
  EXPECT_FALSE(fs::exists(out("x.exr")));
}

// Bricks: bad grids are one-line errors with no output; a good one renders
// the same image as none (the kernel tests check every mode).
TEST_F(Cli, BadBricksAndAGoodOne) {
  const std::string o = " -o " + out("x.png");
  const std::string v = "--volume builtin:coulomb:24 --size 16x16 ";
  expect_one_line_error(run_cli(v + "--bricks 0,1,1" + o), "--bricks: 0 bricks along x");
  expect_one_line_error(run_cli(v + "--bricks 1,65,1" + o), "must be 1 to 64");
  expect_one_line_error(run_cli(v + "--bricks a,1,1" + o), "'a' is not an integer");
  expect_one_line_error(run_cli(v + "--bricks 1,1,24" + o),
                        "bricks: 24 along z for a volume of 24 voxels there");
  EXPECT_FALSE(fs::exists(out("x.png")));
  const std::string scene = out("bricks.json");
  std::ofstream(scene) << R"({"bricks": [2, 0, 1]})";
  expect_one_line_error(run_cli("--scene " + scene + o), "bricks.json");
  EXPECT_FALSE(fs::exists(out("x.png")));
  ASSERT_EQ(run_cli(v + "--bricks 3,2,1 -o " + out("b.exr")).exit_code, 0);
  ASSERT_EQ(run_cli(v + "-o " + out("a.exr")).exit_code, 0);
  const Stored a = read_stored(out("a.exr")), b = read_stored(out("b.exr"));
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  ASSERT_FALSE(a.pixels.empty());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    if (std::isinf(a.pixels[i]) && a.pixels[i] == b.pixels[i]) continue;  // depth: no hit
    worst = std::max(worst, double(std::fabs(a.pixels[i] - b.pixels[i])));
  }
  EXPECT_LE(worst, 1e-5);
}

// Several devices: a comma-separated --device list, or --sub-devices
// (device fission), render sort-last and give the one-device image; bad
// lists are one-line errors with no output.
TEST_F(Cli, SeveralDevicesAndBadOnes) {
  const std::string o = " -o " + out("x.png");
  const std::string v = "--volume builtin:coulomb:24 --size 40x70 ";
  expect_one_line_error(run_cli(v + "--device no-such-device,cpu" + o),
                        "no OpenCL device matches name 'no-such-device'");
  expect_one_line_error(run_cli(v + "--sub-devices 4096" + o), "outside [0, 64]");
  expect_one_line_error(run_cli(v + "--sub-devices -2" + o), "is negative");
  expect_one_line_error(run_cli(v + "--sub-devices 64" + o), "sub-devices");
  EXPECT_FALSE(fs::exists(out("x.png")));
  ASSERT_EQ(run_cli(v + "-o " + out("one.exr")).exit_code, 0);
  const Stored one = read_stored(out("one.exr"));
  ASSERT_FALSE(one.pixels.empty());
  for (const std::string flags : {"--sub-devices 2", "--device ,", "--device , --bricks 2,3,1"}) {
    const Result r = run_cli(v + flags + " -o " + out("many.exr"));
    ASSERT_EQ(r.exit_code, 0) << flags << ": " << r.stderr_text;
    const Stored many = read_stored(out("many.exr"));
    ASSERT_EQ(one.pixels.size(), many.pixels.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < one.pixels.size(); ++i) {
      if (std::isinf(one.pixels[i]) && one.pixels[i] == many.pixels[i]) continue;  // no hit
      worst = std::max(worst, double(std::fabs(one.pixels[i] - many.pixels[i])));
    }
    EXPECT_LE(worst, 1e-5) << flags;
  }
}

// EXR gets the depth channel Z: the camera-space depth where the opacity
// first reaches --depth-threshold, +inf where it never does; a crop box
// and clipping planes make whole regions miss.
TEST_F(Cli, ExrHasADepthChannel) {
  const std::string tf = out("clear.json");  // isosurfaces only
  std::ofstream(tf) << R"({"colors": [[0, 1, 1, 1], [1, 1, 1, 1]],
                           "attenuation": [[0, 0], [1, 0]]})";
  const Result r = run_cli("--volume builtin:sphere:32 --tf " + tf +
                           " --iso 0.5:0.9:#ffffff --projection orthographic --size 32x32"
                           " --crop -1,1,-1,0.5,-1,1 --clip 1,0,0,0.6 -o " +
                           out("z.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(out("z.exr"));
  ASSERT_TRUE(in);
  const OIIO::ImageSpec spec = in->spec();
  ASSERT_EQ(spec.nchannels, 5);
  EXPECT_EQ(spec.channelnames[4], "Z");
  std::vector<float> px(std::size_t(spec.width) * spec.height * 5);
  ASSERT_TRUE(in->read_image(0, 0, 0, 5, OIIO::TypeDesc::FLOAT, px.data()));
  int finite = 0, infinite = 0;
  for (std::size_t i = 0; i < px.size() / 5; ++i) {
    const float z = px[i * 5 + 4], a = px[i * 5 + 3];
    if (std::isinf(z)) {
      EXPECT_LT(a, 0.5f);
      ++infinite;
    } else {
      EXPECT_GE(a, 0.5f);
      EXPECT_GT(z, 0.0f);
      ++finite;
    }
  }
  EXPECT_GT(finite, 50);
  EXPECT_GT(infinite, 50);
}
