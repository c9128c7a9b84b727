#include "render/kernel_params.hpp"

#include <algorithm>
#include <cmath>
#include <clrender/error.hpp>
#include <glm/geometric.hpp>

#include "render/empty_space.hpp"

namespace clrender::detail {
namespace {

Float4 f4(glm::dvec3 v, double w = 0.0) { return {float(v.x), float(v.y), float(v.z), float(w)}; }

const char* voxel_c_type(VoxelType t) {
  switch (t) {
    case VoxelType::UInt8:
      return "uchar";
    case VoxelType::Int16:
      return "short";
    case VoxelType::UInt16:
      return "ushort";
    case VoxelType::Float32:
      return "float";
  }
  return "float";
}

int voxel_kind(VoxelType t) {
  switch (t) {
    case VoxelType::UInt8:
      return CLR_VOXEL_U8;
    case VoxelType::Int16:
      return CLR_VOXEL_S16;
    case VoxelType::UInt16:
      return CLR_VOXEL_U16;
    case VoxelType::Float32:
      return CLR_VOXEL_F32;
  }
  return CLR_VOXEL_F32;
}

}  // namespace

double step_world(const Volume& volume, const RenderSettings& settings) {
  const glm::dvec3 s = volume.spacing();
  return settings.step_voxels * std::min({s.x, s.y, s.z});
}

int field_option(const Volume& volume, const RenderSettings& settings) {
  if (settings.field_evaluation == FieldEvaluation::Grid) return CLR_FIELD_GRID;
  if (!volume.field()) {
    throw InputError(
        "analytic field evaluation needs a built-in procedural volume "
        "(builtin:NAME); this volume is a voxel grid");
  }
  switch (volume.field()->kind) {
    case FieldKind::Coulomb:
      return CLR_FIELD_COULOMB;
    case FieldKind::MarschnerLobb:
      return CLR_FIELD_MARSCHNER_LOBB;
    case FieldKind::Hydrogen:
      return CLR_FIELD_HYDROGEN;
    case FieldKind::Sphere:
      return CLR_FIELD_SPHERE;
    case FieldKind::Ramp:
      return CLR_FIELD_RAMP;
  }
  return CLR_FIELD_GRID;
}

int blend_option(const RenderSettings& settings) {
  switch (settings.blend) {
    case Blend::Composite:
      return CLR_BLEND_COMPOSITE;
    case Blend::Max:
      return CLR_BLEND_MAX;
    case Blend::Min:
      return CLR_BLEND_MIN;
    case Blend::Average:
      return CLR_BLEND_AVERAGE;
  }
  return CLR_BLEND_COMPOSITE;
}

int rays_per_item(const RenderTuning& tuning, bool cpu_device) {
  if (tuning.rays_per_item != 0) return tuning.rays_per_item;
  return cpu_device ? 16 : 1;
}

Tile lane_tile(int lanes) {
  switch (lanes) {
    case 4:
      return {2, 2};
    case 8:
      return {4, 2};
    case 16:
      return {4, 4};
    default:
      return {1, 1};
  }
}

int prefetch_distance(const RenderTuning& tuning, bool cpu_device, std::size_t volume_bytes) {
  if (tuning.prefetch_distance >= 0) return tuning.prefetch_distance;
  return cpu_device && volume_bytes >= kPrefetchFromBytes ? 4 : 0;
}

std::string raymarch_options(const Volume& volume, const RenderSettings& settings,
                             const RenderTuning& tuning, const MarchVariant& variant) {
  const int lanes = variant.lanes;
  std::string o = "-DCLR_FIELD=" + std::to_string(field_option(volume, settings));
  o += " -DCLR_LANES=" + std::to_string(lanes);
  o += std::string(" -DCLR_VOXEL_T=") + voxel_c_type(volume.type());
  o += " -DCLR_VOXEL_KIND=" + std::to_string(voxel_kind(volume.type()));
  o += std::string(" -DCLR_INTEGRAL_SCALE_INVARIANT=") +
       (settings.integral == Integral::ScaleInvariant ? "1" : "0");
  o += std::string(" -DCLR_CLASSIFICATION_PREINTEGRATED=") +
       (settings.classification == Classification::Preintegrated ? "1" : "0");
  if (settings.integral == Integral::Standard && tuning.standard_always_3d) {
    o += " -DCLR_STANDARD_ALWAYS_3D=1";
  }
  if (variant.skip_empty) o += " -DCLR_EMPTY_SPACE_SKIP=1";
  if (variant.bricked) o += " -DCLR_BRICKED=1";
  if (variant.voxel_block > 0) o += " -DCLR_VOXEL_BLOCK=" + std::to_string(variant.voxel_block);
  if (variant.prefetch > 0) o += " -DCLR_PREFETCH=" + std::to_string(variant.prefetch);
  if (settings.shading != Shading::None) {
    const int mode = settings.shading == Shading::Phong          ? CLR_SHADING_PHONG
                     : settings.shading == Shading::Transmissive ? CLR_SHADING_TRANSMISSIVE
                                                                 : CLR_SHADING_TRANSMISSIVE_DIFFUSE;
    o += " -DCLR_SHADING=" + std::to_string(mode);
  }
  if (settings.blend != Blend::Composite)
    o += " -DCLR_BLEND=" + std::to_string(blend_option(settings));
  if (settings.silhouette != Silhouette::Off) {
    o += " -DCLR_SILHOUETTE=" + std::to_string(settings.silhouette == Silhouette::Exact
                                                   ? CLR_SILHOUETTE_EXACT
                                                   : CLR_SILHOUETTE_APPROX);
  }
  return o;
}

RenderParams make_render_params(const Volume& volume, const TransferFunction& tf,
                                const Camera& camera, const RenderSettings& settings,
                                const RenderTuning& tuning) {
  settings.validate();
  tuning.validate();
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(),
                                        double(settings.width) / settings.height);
  RenderParams p{};
  p.eye = f4(frame.eye);
  p.forward = f4(frame.forward);
  p.right = f4(frame.right);
  p.up = f4(frame.up);
  p.origin = f4(volume.origin());
  p.inv_spacing = f4(1.0 / volume.spacing());
  if (volume.field()) {
    const glm::dvec3 lo = volume.field()->domain_lo(), hi = volume.field()->domain_hi();
    p.field_lo = f4(lo);
    p.field_step = f4((hi - lo) / glm::dvec3(volume.dims() - 1));
  }
  p.dims = {volume.dims().x, volume.dims().y, volume.dims().z, 0};
  // One brick, the whole volume (set per pass when bricked).
  p.brick_origin = {0, 0, 0, 0};
  p.brick_dims = p.dims;
  p.own_lo = {-INFINITY, -INFINITY, -INFINITY, 0.0f};
  p.own_hi = {INFINITY, INFINITY, INFINITY, 0.0f};
  const auto [lo, hi] = tf.domain_or(volume.value_min(), volume.value_max());
  p.value_lo = float(lo);
  p.value_scale = float(1.0 / (hi - lo));
  p.step_world = float(step_world(volume, settings));
  p.termination_opacity = float(settings.termination_opacity);
  p.width = settings.width;
  p.height = settings.height;
  p.projection = frame.projection == Projection::Perspective ? CLR_PROJECTION_PERSPECTIVE
                                                             : CLR_PROJECTION_ORTHOGRAPHIC;
  p.tf_size = tuning.tf_table_size;
  p.table_size = settings.table_size;
  p.table_depth = settings.table_depth;
  p.light_count = settings.lights.empty() ? 1 : int(settings.lights.size());  // or the headlight
  p.ambient = float(settings.ambient);
  p.specular = f4(settings.specular, settings.shininess);
  const glm::ivec3 m = macro_dims(volume);
  p.macro_dims = {m.x, m.y, m.z, macro_cell_size(volume.dims())};
  p.clip_count = int(clip_half_spaces(settings).size());
  p.depth_threshold = float(settings.depth_threshold);
  return p;
}

std::vector<Float4> clip_half_spaces(const RenderSettings& settings) {
  std::vector<Float4> block;
  for (const ClipPlane& c : settings.clip_planes) {
    const double len = glm::length(c.normal);
    block.push_back(f4(c.normal / len, c.offset / len));
  }
  if (settings.crop) {
    for (int k = 0; k < 3; ++k) {
      glm::dvec3 n(0.0);
      n[k] = 1.0;
      block.push_back(f4(-n, -settings.crop->lo[k]));  // x_k >= lo_k
      block.push_back(f4(n, settings.crop->hi[k]));    // x_k <= hi_k
    }
  }
  return block;
}

std::vector<Float4> resample_transfer_function(const TransferFunction& tf, int n) {
  std::vector<Float4> table(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double x = double(i) / (n - 1);
    table[std::size_t(i)] = f4(tf.color(x), tf.attenuation(x));
  }
  return table;
}

bool uses_empty_space_skipping(const Volume& volume, const RenderSettings& settings,
                               const RenderTuning& tuning) {
  // Composite skips the cells without attenuation, max and min those that
  // cannot change the ray's extreme; a mean sees every cell.
  return tuning.empty_space_skipping && settings.blend != Blend::Average &&
         field_option(volume, settings) == CLR_FIELD_GRID;
}

double skip_margin(const RenderSettings& settings, const RenderTuning& tuning) {
  // Lookups interpolate between neighbouring entries: a cell's range must
  // stay clear of attenuation by two entries of whichever table is read.
  return 2.0 / (settings.table_size - 1) + 2.0 / (tuning.tf_table_size - 1);
}

std::vector<Float4> world_lights(const Camera& camera, const Volume& volume,
                                 const RenderSettings& settings) {
  const RayFrame frame = make_ray_frame(camera, volume.box_min(), volume.box_max(),
                                        double(settings.width) / settings.height);
  const glm::dvec3 right = glm::normalize(frame.right), up = glm::normalize(frame.up);
  std::vector<Light> lights = settings.lights;
  if (lights.empty()) lights.push_back(Light{});  // the headlight
  std::vector<Float4> block;
  for (const Light& l : lights) {
    glm::dvec3 d = l.camera_relative
                       ? l.direction.x * right + l.direction.y * up - l.direction.z * frame.forward
                       : l.direction;
    block.push_back(f4(glm::normalize(d)));
    block.push_back(f4(l.rgb * l.intensity));
  }
  return block;
}

TransferFunction effective_transfer_function(const TransferFunction& tf, const Volume& volume,
                                             const RenderSettings& settings) {
  // The blend modes ignore isosurfaces: no peaks either.
  if (settings.integral == Integral::ScaleInvariant || settings.blend != Blend::Composite ||
      tf.isosurfaces().empty()) {
    return tf;
  }
  const auto [lo, hi] = tf.domain_or(volume.value_min(), volume.value_max());
  return tf.with_isosurface_peaks(settings.iso_peak_width, lo, hi);
}

std::vector<Float4> isosurface_block(const TransferFunction& tf, const Volume& volume) {
  const auto [lo, hi] = tf.domain_or(volume.value_min(), volume.value_max());
  std::vector<Isosurface> isos;
  for (const Isosurface& iso : tf.isosurfaces()) {
    if (iso.opacity > 0.0) isos.push_back(iso);  // opacity 0 is a no-op
  }
  std::sort(isos.begin(), isos.end(),
            [](const Isosurface& a, const Isosurface& b) { return a.value < b.value; });
  std::vector<Float4> block;
  for (const Isosurface& iso : isos) {
    block.push_back({float((iso.value - lo) / (hi - lo)), float(iso.opacity), 0.0f, 0.0f});
    block.push_back(f4(iso.rgb));
  }
  return block;
}

}  // namespace clrender::detail
