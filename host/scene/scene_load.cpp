// What a scene names, loaded: its volume (whole, its grid, or a box of it),
// its transfer function, its devices, its slice view's settings and a
// turntable's cameras.
#include <clrender/error.hpp>
#include <clrender/scene.hpp>
#include <cmath>
#include <glm/geometric.hpp>

#include "scene/scene_internal.hpp"

namespace clrender {

using namespace scene_detail;

namespace {

// Figure 1(c): a red isosurface around each charge and a blue one enclosing
// them, over a faint haze.
TransferFunction coulomb_figure_1c() {
  return TransferFunction({{0.0, {0.55, 0.65, 1.0}}}, {{0.0, 0.0}, {0.08, 0.6}, {0.3, 0.0}},
                          {{2.4, 0.35, {0.15, 0.3, 1.0}}, {5.0, 0.55, {1.0, 0.15, 0.1}}});
}

// The raw layout of a source with raw_dims.
RawLayout raw_layout_of(const VolumeSource& v) {
  RawLayout layout;
  layout.dims = *v.raw_dims;
  layout.type = v.raw_type;
  layout.byte_order = v.raw_byte_order;
  if (v.raw_spacing) layout.spacing = *v.raw_spacing;
  return layout;
}

// Throws unless the source names raw-spacing only with raw-dims.
void check_raw_keys(const VolumeSource& v) {
  if (!v.raw_dims && v.raw_spacing) throw InputError("raw-spacing needs raw-dims");
}

ReadOptions read_options_of(const VolumeSource& v) {
  ReadOptions options;
  options.series = v.series;
  return options;
}

}  // namespace

Volume load_volume(const Scene& scene) {
  const VolumeSource& v = scene.volume;
  check_raw_keys(v);
  Volume volume = [&] {
    if (v.raw_dims) return read_raw(v.spec, raw_layout_of(v));
    if (!is_builtin(v.spec)) return read_volume(v.spec, read_options_of(v));
    const auto [field, n] = parse_builtin(v.spec, "volume");
    return Volume::from_field(field, n);
  }();
  if (v.spacing_scale != 1.0) volume = volume.scaled(v.spacing_scale);
  return volume;
}

std::optional<VolumeGrid> volume_grid(const Scene& scene) {
  const VolumeSource& v = scene.volume;
  check_raw_keys(v);
  // Warnings come with load_volume_part's read, not twice.
  Log quiet;
  ReadOptions options = read_options_of(v);
  options.log = &quiet;
  std::optional<VolumeGrid> grid;
  if (v.raw_dims) {
    grid = read_raw_grid(v.spec, raw_layout_of(v), options);
  } else if (!is_builtin(v.spec)) {
    grid = read_volume_grid(v.spec, options);
  }
  if (grid && v.spacing_scale != 1.0) {
    // As Volume::scaled, which load_volume_part applies.
    check_spacing_scale(v.spacing_scale);
    grid->spacing *= v.spacing_scale;
    grid->origin *= v.spacing_scale;
  }
  return grid;
}

Volume load_volume_part(const Scene& scene, VoxelBox box) {
  const VolumeSource& v = scene.volume;
  check_raw_keys(v);
  if (!v.raw_dims && is_builtin(v.spec)) {
    throw InputError(v.spec + ": a built-in field has no file to read a box of; load the whole");
  }
  Volume part = v.raw_dims ? read_raw_part(v.spec, raw_layout_of(v), box)
                           : read_volume_part(v.spec, box, read_options_of(v));
  if (v.spacing_scale != 1.0) part = part.scaled(v.spacing_scale);
  return part;
}

TransferFunction load_transfer_function(const Scene& scene, const Volume& volume) {
  const TransferFunctionSource& t = scene.tf;
  if (int(!t.path.empty()) + int(!t.inline_json.empty()) + int(!t.preset.empty()) > 1) {
    throw InputError("tf and tf-preset: give one, not both");
  }
  std::optional<TransferFunction> chosen;
  if (!t.preset.empty()) chosen = builtin_preset(t.preset);
  if (!t.inline_json.empty()) chosen = parse_transfer_function(t.inline_json, "tf (inline)");
  if (!t.path.empty()) chosen = read_transfer_function(t.path);
  if (t.iso.empty()) {
    if (chosen) return *chosen;
    if (volume.field() && volume.field()->kind == FieldKind::Coulomb) return coulomb_figure_1c();
    return TransferFunction::default_for_volume();
  }
  // `iso` adds to the chosen function's isosurfaces; without one only they render.
  std::vector<Isosurface> all = chosen ? chosen->isosurfaces() : std::vector<Isosurface>{};
  all.insert(all.end(), t.iso.begin(), t.iso.end());
  return chosen ? chosen->with_isosurfaces(all) : TransferFunction::isosurfaces_only(all);
}

std::vector<Device> open_devices(const Scene& scene) {
  const SceneOutput& out = scene.output;
  const std::optional<DeviceType> type =
      out.device_type.empty() ? std::nullopt
                              : std::optional(parse_device_type(out.device_type, "device-type"));
  // "A,B": two names; "," two default choices.
  std::vector<std::string> names(1);
  for (char c : out.device) {
    if (c == ',') {
      names.emplace_back();
    } else {
      names.back() += c;
    }
  }
  if (out.sub_devices < 0 || out.sub_devices > 64) {
    throw InputError("sub-devices: " + std::to_string(out.sub_devices) + " is outside [0, 64]");
  }
  std::vector<Device> devices;
  for (const std::string& n : names) {
    Device d(DeviceSelector{n, type});
    if (out.sub_devices <= 1) {
      devices.push_back(std::move(d));
      continue;
    }
    for (Device& part : d.split(out.sub_devices)) devices.push_back(std::move(part));
  }
  return devices;
}

SliceSettings slice_settings(const Scene& scene) {
  SliceSettings s;
  const SliceView view = scene.output.slice.value_or(SliceView{});
  s.axis = view.axis;
  s.position = view.position;
  s.isolines = scene.output.isolines;
  s.width = scene.settings.width;
  s.height = scene.settings.height;
  s.field_evaluation = scene.settings.field_evaluation;
  return s;
}

Camera turntable_camera(const Camera& camera, int k, int n) {
  Camera frame = camera;
  const double degrees = 360.0 * k / n;
  if (!camera.explicit_eye) {
    frame.azimuth_deg = camera.azimuth_deg + degrees;
    return frame;
  }
  // Rodrigues' rotation of the eye about the up axis through the look-at point.
  const double t = degrees * M_PI / 180.0;
  const glm::dvec3 axis = glm::normalize(camera.up), v = camera.eye - camera.look_at;
  frame.eye = camera.look_at + v * std::cos(t) + glm::cross(axis, v) * std::sin(t) +
              axis * glm::dot(axis, v) * (1.0 - std::cos(t));
  return frame;
}

}  // namespace clrender
