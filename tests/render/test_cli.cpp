// The clrender command: bad input gets one clear line and a non-zero exit,
// and never leaves an output file behind.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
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
  EXPECT_FALSE(fs::exists(out("x.png")));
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
  EXPECT_GE(scenes, 18);
}

TEST_F(Cli, SliceView) {
  const Result ok = run_cli("--slice y:0.3 --isolines 8 --size 32x24 -o " + out("s.png"));
  EXPECT_EQ(ok.exit_code, 0) << ok.stderr_text;
  EXPECT_TRUE(fs::exists(out("s.png")));
  expect_one_line_error(run_cli("--slice w:0.5 -o " + out("x.png")), "AXIS");
  expect_one_line_error(run_cli("--slice z:2 -o " + out("x.png")), "position");
  EXPECT_FALSE(fs::exists(out("x.png")));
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
