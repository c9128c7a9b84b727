#pragma once
// --turntable N: N frames around the volume, the camera turned by 360/N
// degrees about its up axis each time, written as numbered images and an
// animated GIF, with a progress bar when stderr is a terminal.
#include <unistd.h>

#include <clrender/io.hpp>
#include <clrender/renderer.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <glm/geometric.hpp>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "scene_config.hpp"

namespace clrender::cli {

struct Turntable {
  int frames;          ///< N
  double fps;          ///< of the GIF
  bool quiet;          ///< no progress bar, no notes
  std::string output;  ///< -o: out.png gives out_0000.png ... and out.gif; out.gif the GIF alone
};

/// Frame i of n: the camera turned by 360 i / n degrees about the up axis (an
/// orbit camera's azimuth; an explicit eye around its look-at point, by
/// Rodrigues' rotation). `scene` records the frame's camera.
inline Camera turntable_camera(const Camera& camera, int i, int n, nlohmann::ordered_json& scene) {
  Camera frame = camera;
  const double degrees = 360.0 * i / n;
  if (!camera.explicit_eye) {
    frame.azimuth_deg = camera.azimuth_deg + degrees;
    scene["azimuth"] = frame.azimuth_deg;
    return frame;
  }
  const double t = degrees * M_PI / 180.0;
  const glm::dvec3 k = glm::normalize(camera.up), v = camera.eye - camera.look_at;
  frame.eye = camera.look_at + v * std::cos(t) + glm::cross(k, v) * std::sin(t) +
              k * glm::dot(k, v) * (1.0 - std::cos(t));
  scene["eye"] = {frame.eye.x, frame.eye.y, frame.eye.z};
  return frame;
}

/// out.png, frame 7 of 36 -> out_0007.png (more digits past 10000 frames).
inline std::string numbered_path(const std::string& output, int i, int n) {
  const std::filesystem::path p(output);
  const std::size_t digits = std::max<std::size_t>(4, std::to_string(n - 1).size());
  std::string number = std::to_string(i);
  number = "_" + std::string(digits - number.size(), '0') + number;
  return (p.parent_path() / (p.stem().string() + number + p.extension().string())).string();
}

inline void show_progress(int done, int total) {
  constexpr int kWidth = 30;
  const int filled = done * kWidth / total;
  std::fprintf(stderr, "\rturntable [%s%s] %d/%d", std::string(filled, '#').c_str(),
               std::string(kWidth - filled, '.').c_str(), done, total);
  if (done == total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

/// Renders and writes the frames; each frame's metadata holds its own scene
/// (`scene` with the frame's camera), so `clrender --scene FRAME` renders it
/// again. The output paths are checked before the first frame is rendered.
inline void render_turntable(Renderer& renderer, const Camera& camera,
                             const RenderSettings& settings, const Turntable& t,
                             const nlohmann::ordered_json& scene,
                             const std::optional<glm::dvec4>& background) {
  const bool gif_only = lower_extension(t.output) == ".gif";
  if (!gif_only) check_image_path(numbered_path(t.output, 0, t.frames));
  std::optional<AnimationWriter> gif;
  if (gif_only || AnimationWriter::supported()) {
    gif.emplace(std::filesystem::path(t.output).replace_extension(".gif").string(), t.fps,
                background);
  } else if (!t.quiet) {
    std::cerr << "clrender: this OpenImageIO writes no animated GIF; numbered frames only\n";
  }
  const bool progress = !t.quiet && ::isatty(STDERR_FILENO);
  for (int i = 0; i < t.frames; ++i) {
    nlohmann::ordered_json frame_scene = scene;
    frame_scene.erase("turntable");
    frame_scene.erase("fps");
    const Image image =
        renderer.render(turntable_camera(camera, i, t.frames, frame_scene), settings);
    if (!gif_only) {
      write_image(numbered_path(t.output, i, t.frames), image, background,
                  metadata_for(frame_scene));
    }
    if (gif) gif->add_frame(image);
    if (progress) show_progress(i + 1, t.frames);
  }
  if (gif) gif->finish();
}

}  // namespace clrender::cli
