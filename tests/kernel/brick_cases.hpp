#pragma once
// Scenes and comparisons shared by the brick tests (test_bricks.cpp) and the
// sort-last tests (test_sort_last.cpp): a volume with no axis a multiple of
// a brick grid, the modes every split must reproduce, and channel
// differences that match infinities and NaNs.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

namespace clrender::test_bricks {

constexpr double kTolerance = 1e-5;

// Coulomb on a 41 x 37 x 33 grid (no axis a multiple of a brick grid), as
// uint16 (the paired 16-bit loads of the sampler) over [0, 60000], with
// spacing `spacing`.
inline Volume coulomb_uint16(glm::dvec3 spacing) {
  const Volume f = Volume::from_field(ProceduralField{FieldKind::Coulomb}, 41);
  const glm::ivec3 dims(41, 37, 33);
  std::vector<std::byte> bytes(std::size_t(dims.x) * dims.y * dims.z * 2);
  std::size_t i = 0;
  for (int k = 0; k < dims.z; ++k)
    for (int j = 0; j < dims.y; ++j)
      for (int x = 0; x < dims.x; ++x, ++i) {
        const double v = (f.voxel(x, j, k) - f.value_min()) / (f.value_max() - f.value_min());
        const std::uint16_t q = std::uint16_t(std::lround(60000.0 * v));
        std::memcpy(bytes.data() + 2 * i, &q, 2);
      }
  return Volume(dims, spacing, {-1.0, -0.5, 0.25}, VoxelType::UInt16, std::move(bytes));
}

struct Mode {
  std::string name;
  std::function<void(RenderSettings&)> settings;
  // Isosurfaces and a transfer function in normalised units [0, 1] of the
  // volume's range (mapped to data units below).
  bool isosurfaces = false;
  // Attenuation over the whole range (the blend modes' low values show).
  bool dense = false;
};

inline std::vector<Mode> modes() {
  using S = RenderSettings;
  return {
      {"si_pre", [](S&) {}},
      {"si_post", [](S& s) { s.classification = Classification::Post; }},
      {"std_pre", [](S& s) { s.integral = Integral::Standard; }},
      {"std_post",
       [](S& s) {
         s.integral = Integral::Standard;
         s.classification = Classification::Post;
       }},
      {"si_pre_iso_phong", [](S& s) { s.shading = Shading::Phong; }, true},
      {"si_post_iso_transmissive_exact",
       [](S& s) {
         s.classification = Classification::Post;
         s.shading = Shading::Transmissive;
         s.silhouette = Silhouette::Exact;
       },
       true},
      {"si_pre_iso_approx", [](S& s) { s.silhouette = Silhouette::Approx; }, true},
      {"std_pre_iso_phong",
       [](S& s) {
         s.integral = Integral::Standard;
         s.shading = Shading::Phong;
       },
       true},
      {"blend_max", [](S& s) { s.blend = Blend::Max; }},
      {"blend_min", [](S& s) { s.blend = Blend::Min; }, false, true},
      {"blend_average", [](S& s) { s.blend = Blend::Average; }, false, true},
      {"clipped_cropped",
       [](S& s) {
         s.clip_planes = {{{1.0, 0.4, 0.2}, -0.3}, {{-0.3, 0.0, 1.0}, 0.8}};
         s.crop = CropBox{{-0.9, -0.4, 0.3}, {-0.05, 0.35, 1.0}};
       },
       true, true},
      {"clipped_blend_max",
       [](S& s) {
         s.blend = Blend::Max;
         s.clip_planes = {{{1.0, 0.4, 0.2}, -0.3}};
       }},
      {"early_termination", [](S& s) { s.termination_opacity = 0.4; }, true},
      {"long_steps", [](S& s) { s.step_voxels = 2.7; }, true},
      {"long_steps_blend_max",
       [](S& s) {
         s.step_voxels = 3.1;
         s.blend = Blend::Max;
       }},
  };
}

inline TransferFunction transfer_function(const Volume& v, bool isosurfaces, bool dense = false) {
  const double lo = v.value_min(), hi = v.value_max();
  const auto at = [&](double t) { return lo + t * (hi - lo); };
  std::vector<Isosurface> isos;
  if (isosurfaces) {
    isos = {{at(0.55), 0.45, {1.0, 0.4, 0.1}}, {at(0.7), 0.6, {0.2, 0.6, 1.0}}};
  }
  return TransferFunction({{0.0, {0.1, 0.2, 0.9}}, {0.5, {0.9, 0.9, 0.3}}, {1.0, {1.0, 0.2, 0.1}}},
                          {{0.0, dense ? 2.0 : 0.0}, {0.3, dense ? 2.0 : 0.0}, {0.6, 4.0}, {1.0, 12.0}},
                          isos);
}

inline Image render(Renderer& renderer, const Camera& camera, const RenderSettings& settings,
             glm::ivec3 bricks, int lanes, bool skipping) {
  RenderTuning tuning;
  tuning.bricks = bricks;
  tuning.rays_per_item = lanes;
  tuning.empty_space_skipping = skipping;
  Image image = renderer.render(camera, settings, tuning);
  EXPECT_EQ(renderer.last_stats().bricks, bricks);
  return image;
}

// Largest difference of two float channels, infinities and NaNs matching.
// An orbit camera on the test volume (zoomed in a little).
inline Camera view_camera(Projection projection, double azimuth, double elevation) {
  Camera camera;
  camera.projection = projection;
  camera.azimuth_deg = azimuth;
  camera.elevation_deg = elevation;
  camera.zoom = projection == Projection::Orthographic ? 1.3 : 1.1;
  return camera;
}

inline double channel_difference(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return INFINITY;
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) || std::isnan(b[i])) {
      if (std::isnan(a[i]) != std::isnan(b[i])) return INFINITY;
      continue;
    }
    if (std::isinf(a[i]) || std::isinf(b[i])) {
      if (a[i] != b[i]) return INFINITY;
      continue;
    }
    worst = std::max(worst, double(std::fabs(a[i] - b[i])));
  }
  return worst;
}

}  // namespace clrender::test_bricks
