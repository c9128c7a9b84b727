// The scene session (include/clrender/session.hpp): it loads, opens and
// uploads only what the scene's keys say changed, a failed commit leaves it
// as it was, and its images are the ones a Renderer given the same volume
// and transfer function makes.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/renderer.hpp>
#include <clrender/scene.hpp>
#include <clrender/session.hpp>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "device_fixture.hpp"
#include "image_compare.hpp"

using namespace clrender;

namespace {

// The tests' device, shared with the session (which does not own it).
std::vector<std::shared_ptr<Device>> test_devices(const Scene&) {
  return {std::shared_ptr<Device>(&test::shared_device(), [](Device*) {})};
}

Scene small_scene(const std::string& volume = "builtin:sphere:24") {
  Scene s;
  s.volume.spec = volume;
  s.settings.width = s.settings.height = 32;
  s.settings.table_size = 64;
  return s;
}

void expect_same_pixels(const Image& a, const Image& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.depth, b.depth);
}

// A Renderer handed the scene's volume and transfer function by hand.
Image direct_render(const Scene& s) {
  const Volume volume = load_volume(s);
  Renderer renderer(test::shared_device());
  renderer.set_volume(volume);
  renderer.set_transfer_function(load_transfer_function(s, volume));
  return renderer.render(s.camera, s.settings, s.tuning);
}

struct TempFile {
  std::string path;
  explicit TempFile(const std::string& name, const std::string& text)
      : path((std::filesystem::temp_directory_path() /
              (name + "_" + std::to_string(::getpid()))).string()) {
    std::ofstream(path) << text;
  }
  ~TempFile() { std::remove(path.c_str()); }
};

}  // namespace

TEST(Session, ACameraOrSettingsChangeLoadsNothingAndUploadsNothing) {
  SceneSession session(test_devices);
  Scene s = small_scene();
  const Image first = *session.render(s);
  EXPECT_EQ(session.counters().volume_loads, 1);
  EXPECT_EQ(session.counters().volume_uploads, 1);
  EXPECT_EQ(session.counters().transfer_function_loads, 1);
  EXPECT_EQ(session.counters().device_opens, 1);
  s.camera.azimuth_deg = 40.0;
  s.settings.step_voxels = 0.25;
  s.settings.shading = Shading::Phong;
  s.background = glm::dvec4(0, 0, 0, 1);
  (void)session.render(s);
  const SessionCounters& c = session.counters();
  EXPECT_EQ(c.volume_loads, 1);
  EXPECT_EQ(c.volume_uploads, 1);
  EXPECT_EQ(c.transfer_function_loads, 1);
  EXPECT_EQ(c.transfer_function_sets, 1);
  EXPECT_EQ(c.device_opens, 1);
  EXPECT_EQ(c.renders, 2);
  EXPECT_EQ(session.volume_version(), 1u);
  EXPECT_EQ(session.transfer_function_version(), 1u);
}

TEST(Session, ATransferFunctionChangeLoadsOnlyTheTransferFunction) {
  SceneSession session(test_devices);
  Scene s = small_scene();
  (void)session.render(s);
  s.tf.iso = {{0.5, 0.6, {1.0, 0.5, 0.2}}};
  const Image with_iso = *session.render(s);
  EXPECT_EQ(session.counters().volume_loads, 1);
  EXPECT_EQ(session.counters().volume_uploads, 1);
  EXPECT_EQ(session.counters().transfer_function_loads, 2);
  EXPECT_EQ(session.counters().transfer_function_sets, 2);
  EXPECT_EQ(session.transfer_function_version(), 2u);
  expect_same_pixels(with_iso, direct_render(s));
  // A preset is a change too; the same preset again is not.
  s.tf.preset = builtin_presets().front().name;
  (void)session.render(s);
  (void)session.render(s);
  EXPECT_EQ(session.counters().transfer_function_loads, 3);
}

TEST(Session, AVolumeChangeLoadsAndUploadsItAndItsDefaultTransferFunction) {
  SceneSession session(test_devices);
  Scene s = small_scene("builtin:sphere:24");
  (void)session.render(s);
  s.volume.spec = "builtin:coulomb:24";  // its default transfer function differs
  const Image coulomb = *session.render(s);
  EXPECT_EQ(session.counters().volume_loads, 2);
  EXPECT_EQ(session.counters().volume_uploads, 2);
  EXPECT_EQ(session.counters().transfer_function_loads, 2);
  expect_same_pixels(coulomb, direct_render(s));
  // The spacing scale decides the volume too.
  s.volume.spacing_scale = 1000.0;
  (void)session.render(s);
  EXPECT_EQ(session.counters().volume_loads, 3);
  EXPECT_DOUBLE_EQ(session.volume().spacing().x, 1000.0 * load_volume(small_scene()).spacing().x);
}

TEST(Session, KeptVolumesAreNotReloadedButAreUploadedAgain) {
  SceneSession::Options options;
  options.kept_volumes = 2;
  SceneSession session(test_devices, options);
  Scene a = small_scene("builtin:sphere:24"), b = small_scene("builtin:ramp:24");
  (void)session.render(a);
  (void)session.render(b);
  const Image again = *session.render(a);
  EXPECT_EQ(session.counters().volume_loads, 2);
  EXPECT_EQ(session.counters().volume_uploads, 3);
  expect_same_pixels(again, direct_render(a));
  // One kept: the default reloads.
  SceneSession one(test_devices);
  (void)one.render(a);
  (void)one.render(b);
  (void)one.render(a);
  EXPECT_EQ(one.counters().volume_loads, 3);
}

TEST(Session, AFailedCommitLeavesTheSessionAsItWas) {
  SceneSession session(test_devices);
  Scene s = small_scene();
  const Image before = *session.render(s);
  Scene bad = s;
  bad.volume.spec = "/nonexistent/volume.nrrd";
  EXPECT_THROW(session.render(bad), InputError);
  Scene bad_tf = s;
  bad_tf.tf.path = "/nonexistent/tf.json";
  EXPECT_THROW(session.render(bad_tf), InputError);
  EXPECT_EQ(session.volume_version(), 1u);
  EXPECT_EQ(session.transfer_function_version(), 1u);
  expect_same_pixels(*session.render(s), before);
  EXPECT_EQ(session.counters().volume_uploads, 1);
  EXPECT_EQ(session.counters().transfer_function_sets, 1);
}

TEST(Session, ReloadTransferFunctionRereadsItsFile) {
  TempFile file("clrender_session_tf.json",
                R"({"colors": [[0, 1, 0, 0], [1, 1, 0, 0]], "attenuation": [[0, 0], [1, 20]]})");
  SceneSession session(test_devices);
  Scene s = small_scene();
  s.tf.path = file.path;
  const Image red = *session.render(s);
  std::ofstream(file.path) << R"({"colors": [[0, 0, 0, 1], [1, 0, 0, 1]], "attenuation": [[0, 0], [1, 20]]})";
  expect_same_pixels(*session.render(s), red);  // the keys did not change
  session.reload_transfer_function();
  const Image blue = *session.render(s);
  EXPECT_EQ(session.counters().transfer_function_loads, 2);
  EXPECT_EQ(session.counters().volume_loads, 1);
  expect_same_pixels(blue, direct_render(s));
  EXPECT_GT(test::compare(blue, red).max_abs, 0.1);
}

TEST(Session, AGivenVolumeIsUsedAndTheMetadataNamesNoSource) {
  SceneSession session(test_devices);
  Scene s = small_scene("builtin:sphere:24");
  const Volume given = load_volume(small_scene("builtin:marschner-lobb:20"));
  session.set_volume(given);
  (void)session.render(s);
  EXPECT_EQ(session.volume().dims(), given.dims());
  EXPECT_TRUE(session.volume_given());
  const Scene recorded = parse_scene(session.metadata_json(s), "metadata", "");
  EXPECT_EQ(recorded.volume.spec, "");
  // Its spacing scale still applies, and the scene's source comes back
  // when the given volume is taken away.
  s.volume.spacing_scale = 2.0;
  (void)session.render(s);
  EXPECT_DOUBLE_EQ(session.volume().spacing().x, 2.0 * given.spacing().x);
  session.set_volume(std::nullopt);
  (void)session.render(s);
  EXPECT_EQ(session.volume().dims(), glm::ivec3(24));
  EXPECT_EQ(session.counters().volume_loads, 3);
}

TEST(Session, ADeviceChangeReopensAndUploadsAgain) {
  int opened = 0;
  SceneSession session([&](const Scene& s) {
    ++opened;
    return test_devices(s);
  });
  Scene s = small_scene();
  (void)session.render(s);
  s.output.device = "no such device, only a different key";
  (void)session.render(s);
  EXPECT_EQ(opened, 2);
  EXPECT_EQ(session.counters().device_opens, 2);
  EXPECT_EQ(session.counters().volume_uploads, 2);
  EXPECT_EQ(session.counters().volume_loads, 1);
  // Fixed devices: the scene's device keys are not looked at.
  SceneSession fixed(test_devices(s));
  (void)fixed.render(s);
  s.output.device = "another";
  (void)fixed.render(s);
  EXPECT_EQ(fixed.counters().device_opens, 1);
}

TEST(Session, TheSliceViewNeedsNoDevice) {
  SceneSession session([](const Scene&) -> std::vector<std::shared_ptr<Device>> {
    throw Error("no device should be opened for a slice view");
  });
  Scene s = small_scene();
  s.output.slice = SliceView{};
  const Image slice = *session.render(s);
  EXPECT_EQ(slice.width, s.settings.width);
  EXPECT_EQ(session.counters().device_opens, 0);
  EXPECT_EQ(session.counters().renders, 0);
}

TEST(Session, ImagesEqualARendererGivenTheSameInputs) {
  SceneSession session(test_devices);
  Scene s = small_scene("builtin:coulomb:24");
  s.settings.classification = Classification::Post;
  s.tuning.bricks = {2, 1, 1};
  expect_same_pixels(*session.render(s), direct_render(s));
  EXPECT_EQ(session.last_stats().bricks, glm::ivec3(2, 1, 1));
}

TEST(Session, ATurntableTurnsTheCameraAndLoadsOnce) {
  SceneSession session(test_devices);
  Scene s = small_scene("builtin:coulomb:24");
  s.output.turntable = 3;
  std::vector<int> seen;
  session.render_turntable(s, [&](int k, const Scene& frame, const Image& image) {
    seen.push_back(k);
    EXPECT_EQ(frame.output.turntable, 0);
    Scene expected = s;
    expected.output.turntable = 0;
    expected.camera = turntable_camera(s.camera, k, 3);
    EXPECT_EQ(scene_metadata_json(frame), scene_metadata_json(expected));
    expect_same_pixels(image, direct_render(expected));
  });
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(session.counters().volume_loads, 1);
  EXPECT_EQ(session.counters().renders, 3);
}
