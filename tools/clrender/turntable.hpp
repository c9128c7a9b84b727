#pragma once
// --turntable N: N frames around the volume (clrender::turntable_camera),
// written as numbered images and an animated GIF, with a progress bar when
// stderr is a terminal.
#include <unistd.h>

#include <algorithm>
#include <clrender/io.hpp>
#include <clrender/scene.hpp>
#include <clrender/session.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

namespace clrender::cli {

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

inline bool is_gif(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".gif";
}

/// Renders and writes scene.output.turntable frames (-o out.png gives
/// out_0000.png ... and out.gif; out.gif the GIF alone). Each frame's
/// metadata holds its own scene, the frame's camera and no turntable, so
/// `clrender --scene FRAME` renders it again. The output paths are checked
/// before the first frame is rendered.
inline void render_turntable(SceneSession& session, const Scene& scene, bool quiet) {
  const SceneOutput& t = scene.output;
  const bool gif_only = is_gif(t.path);
  if (!gif_only) check_image_path(numbered_path(t.path, 0, t.turntable));
  std::optional<AnimationWriter> gif;
  if (gif_only || AnimationWriter::supported()) {
    gif.emplace(std::filesystem::path(t.path).replace_extension(".gif").string(), t.fps,
                scene.background);
  } else if (!quiet) {
    std::cerr << "clrender: this OpenImageIO writes no animated GIF; numbered frames only\n";
  }
  const bool progress = !quiet && ::isatty(STDERR_FILENO);
  session.render_turntable(scene, [&](int i, const Scene& frame, const Image& image) {
    if (!gif_only) {
      const std::string meta = session.metadata_json(frame);
      write_image(numbered_path(t.path, i, t.turntable), image, scene.background, {meta, meta});
    }
    if (gif) gif->add_frame(image);
    if (progress) show_progress(i + 1, t.turntable);
  });
  if (gif) gif->finish();
}

}  // namespace clrender::cli
