#include <clrender/error.hpp>
#include <clrender/settings.hpp>
#include <cmath>
#include <glm/geometric.hpp>

namespace clrender {

void RenderSettings::validate() const {
  if (width < 1 || height < 1 || width > 16384 || height > 16384) {
    throw InputError("settings: image size " + std::to_string(width) + "x" +
                     std::to_string(height) + " outside 1..16384");
  }
  if (!(std::isfinite(step_voxels) && step_voxels >= 1e-3 && step_voxels <= 100.0)) {
    throw InputError("settings: step " + std::to_string(step_voxels) +
                     " voxels outside [0.001, 100]");
  }
  if (!(termination_opacity > 0.0 && termination_opacity <= 1.0)) {
    throw InputError("settings: termination opacity must be in (0, 1]");
  }
  if (table_size < 2 || table_size > 4096) {
    throw InputError("settings: table size " + std::to_string(table_size) + " outside [2, 4096]");
  }
  if (table_depth < 2 || table_depth > 256) {
    throw InputError("settings: table depth " + std::to_string(table_depth) + " outside [2, 256]");
  }
  if (!(iso_peak_width > 0.0 && iso_peak_width <= 1.0)) {
    throw InputError("settings: isosurface peak width must be in (0, 1]");
  }
  if (silhouette != Silhouette::Off && integral != Integral::ScaleInvariant) {
    throw InputError("settings: silhouette enhancement applies to the scale-invariant integral");
  }
  if (blend != Blend::Composite && (shading != Shading::None || silhouette != Silhouette::Off)) {
    throw InputError(std::string("settings: blend ") + to_string(blend) +
                     " takes no shading or silhouettes (composite only)");
  }
  if (lights.size() > 16) throw InputError("settings: at most 16 lights");
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const Light& l = lights[i];
    const std::string where = "settings: light " + std::to_string(i);
    const double len2 = l.direction.x * l.direction.x + l.direction.y * l.direction.y +
                        l.direction.z * l.direction.z;
    if (!(std::isfinite(len2) && len2 > 0.0))
      throw InputError(where + ": direction must be non-zero");
    if (!(std::isfinite(l.intensity) && l.intensity >= 0.0)) {
      throw InputError(where + ": intensity must be >= 0");
    }
    for (int k = 0; k < 3; ++k) {
      if (!(l.rgb[k] >= 0.0 && l.rgb[k] <= 1.0))
        throw InputError(where + ": colour outside [0, 1]");
    }
  }
  if (!(std::isfinite(ambient) && ambient >= 0.0))
    throw InputError("settings: ambient must be >= 0");
  for (int k = 0; k < 3; ++k) {
    if (!(specular[k] >= 0.0 && specular[k] <= 1.0)) {
      throw InputError("settings: specular colour outside [0, 1]");
    }
  }
  if (!(std::isfinite(shininess) && shininess >= 0.0 && shininess <= 10000.0)) {
    throw InputError("settings: shininess must be in [0, 10000]");
  }
  if (clip_planes.size() > std::size_t(kMaxClipPlanes)) {
    throw InputError("settings: " + std::to_string(clip_planes.size()) +
                     " clipping planes, at most " + std::to_string(kMaxClipPlanes));
  }
  for (std::size_t i = 0; i < clip_planes.size(); ++i) {
    const ClipPlane& c = clip_planes[i];
    const std::string where = "settings: clipping plane " + std::to_string(i);
    const double len2 = glm::dot(c.normal, c.normal);
    if (!(std::isfinite(len2) && std::isfinite(c.offset))) {
      throw InputError(where + ": normal and offset must be finite");
    }
    if (!(len2 > 0.0)) throw InputError(where + ": normal must be non-zero");
  }
  if (crop) {
    static const char* axes[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      if (!(std::isfinite(crop->lo[k]) && std::isfinite(crop->hi[k]))) {
        throw InputError(std::string("settings: crop box ") + axes[k] + " bounds must be finite");
      }
      if (!(crop->lo[k] < crop->hi[k])) {
        throw InputError(std::string("settings: crop box ") + axes[k] + "0 = " +
                         std::to_string(crop->lo[k]) + " must be below " + axes[k] + "1 = " +
                         std::to_string(crop->hi[k]));
      }
    }
  }
  if (!(depth_threshold > 0.0 && depth_threshold <= 1.0)) {
    throw InputError("settings: depth threshold must be in (0, 1]");
  }
}

void RenderTuning::validate() const {
  if (rays_per_item != 0 && rays_per_item != 1 && rays_per_item != 4 && rays_per_item != 8 &&
      rays_per_item != 16) {
    throw InputError("tuning: rays per work-item " + std::to_string(rays_per_item) +
                     " is not 0 (automatic), 1, 4, 8 or 16");
  }
  if (tf_table_size < 2 || tf_table_size > 65536) {
    throw InputError("tuning: transfer-function table size outside [2, 65536]");
  }
  if (prefetch_distance < -1 || prefetch_distance > 64) {
    throw InputError("tuning: prefetch distance " + std::to_string(prefetch_distance) +
                     " is not -1 (automatic) or 0 to 64 segments");
  }
  if (voxel_layout != VoxelLayout::Linear && voxel_layout != VoxelLayout::Blocked) {
    throw InputError("tuning: voxel layout is not linear or blocked");
  }
  for (int a = 0; a < 3; ++a) {
    if (bricks[a] < 1 || bricks[a] > kMaxBricksPerAxis) {
      throw InputError("bricks: " + std::to_string(bricks[a]) + " along " + "xyz"[a] +
                       " is outside [1, " + std::to_string(kMaxBricksPerAxis) + "]");
    }
  }
}

const char* to_string(Integral v) {
  return v == Integral::ScaleInvariant ? "scale-invariant" : "standard";
}
const char* to_string(Classification v) {
  return v == Classification::Post ? "post" : "preintegrated";
}
const char* to_string(FieldEvaluation v) {
  return v == FieldEvaluation::Grid ? "grid" : "analytic";
}

const char* to_string(Silhouette v) {
  switch (v) {
    case Silhouette::Off:
      return "off";
    case Silhouette::Exact:
      return "exact";
    case Silhouette::Approx:
      return "approx";
  }
  return "?";
}
const char* to_string(Shading v) {
  switch (v) {
    case Shading::None:
      return "none";
    case Shading::Phong:
      return "phong";
    case Shading::Transmissive:
      return "transmissive";
    case Shading::TransmissiveDiffuse:
      return "transmissive-diffuse";
  }
  return "?";
}
const char* to_string(Blend v) {
  switch (v) {
    case Blend::Composite:
      return "composite";
    case Blend::Max:
      return "max";
    case Blend::Min:
      return "min";
    case Blend::Average:
      return "average";
  }
  return "?";
}
const char* to_string(VoxelLayout v) { return v == VoxelLayout::Blocked ? "blocked" : "linear"; }
VoxelLayout parse_voxel_layout(const std::string& s) {
  for (VoxelLayout v : {VoxelLayout::Linear, VoxelLayout::Blocked}) {
    if (s == to_string(v)) return v;
  }
  throw InputError("--voxel-layout: '" + s + "' is not one of linear, blocked");
}
Blend parse_blend(const std::string& s) {
  for (Blend b : {Blend::Composite, Blend::Max, Blend::Min, Blend::Average}) {
    if (s == to_string(b)) return b;
  }
  throw InputError("--blend: '" + s + "' is not one of composite, max, min, average");
}
Silhouette parse_silhouette(const std::string& s) {
  if (s == "off") return Silhouette::Off;
  if (s == "exact") return Silhouette::Exact;
  if (s == "approx") return Silhouette::Approx;
  throw InputError("--silhouette: '" + s + "' is not one of off, exact, approx");
}
Shading parse_shading(const std::string& s) {
  if (s == "none") return Shading::None;
  if (s == "phong") return Shading::Phong;
  if (s == "transmissive") return Shading::Transmissive;
  if (s == "transmissive-diffuse") return Shading::TransmissiveDiffuse;
  throw InputError("--shading: '" + s +
                   "' is not one of none, phong, transmissive, transmissive-diffuse");
}

Integral parse_integral(const std::string& s) {
  if (s == "scale-invariant") return Integral::ScaleInvariant;
  if (s == "standard") return Integral::Standard;
  throw InputError("--integral: '" + s + "' is not one of scale-invariant, standard");
}
Classification parse_classification(const std::string& s) {
  if (s == "post") return Classification::Post;
  if (s == "preintegrated") return Classification::Preintegrated;
  throw InputError("--classification: '" + s + "' is not one of post, preintegrated");
}
FieldEvaluation parse_field_evaluation(const std::string& s) {
  if (s == "grid") return FieldEvaluation::Grid;
  if (s == "analytic") return FieldEvaluation::Analytic;
  throw InputError("--field: '" + s + "' is not one of grid, analytic");
}

}  // namespace clrender
