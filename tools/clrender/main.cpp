// clrender: render a volume with the scale-invariant or the standard volume
// rendering integral. `clrender --help` lists the flags.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/log.hpp>
#include <clrender/renderer.hpp>
#include <clrender/slice.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scene_config.hpp"
#include "turntable.hpp"

using namespace clrender;

namespace {

struct Options {
  std::string volume = "builtin:coulomb";
  std::string tf_path;
  std::string integral = "scale-invariant";
  std::string classification = "preintegrated";
  int table_size = 256;
  std::vector<std::string> isos;
  double iso_width = 0.02;
  std::string silhouette = "off";
  std::string shading = "none";
  std::vector<std::string> lights;
  double ambient = 0.2;
  std::string specular = "0.5,0.5,0.5";
  double shininess = 32.0;
  std::string field = "grid";
  double step = 0.5;
  std::string size = "512x512";
  std::string projection = "perspective";
  double azimuth = 0.0, elevation = 0.0, zoom = 1.0, fov = 30.0;
  std::vector<double> eye, look_at, up;
  double spacing_scale = 1.0;
  std::string background;
  std::string device;
  std::string device_type;
  bool list_devices = false;
  std::string output = "clrender.png";
  bool output_given = false;
  int frames = 0;
  double termination = 0.99;
  int rays_per_item = 0;
  bool no_skipping = false;
  std::string title;
  std::string slice;
  int isolines = 16;
  // Raw volumes and transfer-function presets (add_format_options).
  std::vector<int> raw_dims;
  std::string raw_type = "uint8", raw_endian = "little";
  std::vector<double> raw_spacing;
  std::string tf_preset;
  bool list_presets = false;
  int turntable = 0;
  double fps = 10.0;
  bool quiet = false;
  nlohmann::ordered_json
      scene;  // this render's scene (absolute paths), kept in the image's metadata
};

constexpr int kDefaultBuiltinGrid = 128;

Volume load_volume(const std::string& spec) {
  const std::string prefix = "builtin:";
  if (spec.rfind(prefix, 0) != 0) return read_volume(spec);
  std::string rest = spec.substr(prefix.size());
  int n = kDefaultBuiltinGrid;
  if (auto colon = rest.find(':'); colon != std::string::npos) {
    const std::string count = rest.substr(colon + 1);
    std::size_t used = 0;
    try {
      n = std::stoi(count, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != count.size()) {
      throw InputError("--volume " + spec + ": grid size '" + count + "' is not an integer");
    }
    rest = rest.substr(0, colon);
  }
  return Volume::from_field(ProceduralField::from_name(rest), n);
}

// A headerless file when --raw-dims is given, otherwise by name.
Volume load_volume(const Options& o) {
  if (o.raw_dims.empty()) {
    if (!o.raw_spacing.empty()) throw InputError("--raw-spacing needs --raw-dims");
    return load_volume(o.volume);
  }
  RawLayout layout;
  layout.dims = {o.raw_dims[0], o.raw_dims[1], o.raw_dims[2]};
  layout.type = parse_sample_type(o.raw_type, "--raw-type");
  if (o.raw_endian != "little" && o.raw_endian != "big") {
    throw InputError("--raw-endian: '" + o.raw_endian + "' is not little or big");
  }
  layout.byte_order = o.raw_endian == "big" ? ByteOrder::Big : ByteOrder::Little;
  if (!o.raw_spacing.empty())
    layout.spacing = {o.raw_spacing[0], o.raw_spacing[1], o.raw_spacing[2]};
  return read_raw(o.volume, layout);
}

// --tf FILE[#Name] or --tf-preset NAME, if either.
std::optional<TransferFunction> chosen_transfer_function(const Options& o) {
  if (!o.tf_path.empty() && !o.tf_preset.empty()) {
    throw InputError("--tf and --tf-preset: give one, not both");
  }
  if (!o.tf_preset.empty()) return builtin_preset(o.tf_preset);
  if (!o.tf_path.empty()) {
    return cli::is_inline(o.tf_path) ? parse_transfer_function(o.tf_path, "tf (inline)")
                                     : read_transfer_function(o.tf_path);
  }
  return std::nullopt;
}

void add_format_options(CLI::App& app, Options& o) {
  app.add_option("--raw-dims", o.raw_dims, "raw volume: X,Y,Z samples (x fastest)")
      ->delimiter(',')
      ->expected(3);
  app.add_option("--raw-type", o.raw_type,
                 "raw volume: int8 | uint8 | int16 | uint16 | int32 | uint32 | int64 | uint64 | "
                 "float32 | float64")
      ->capture_default_str();
  app.add_option("--raw-endian", o.raw_endian, "raw volume: little | big")->capture_default_str();
  app.add_option("--raw-spacing", o.raw_spacing, "raw volume: spacing SX,SY,SZ (1,1,1)")
      ->delimiter(',')
      ->expected(3);
  app.add_option("--tf-preset", o.tf_preset, "built-in transfer function (see --list-presets)");
  app.add_flag("--list-presets", o.list_presets, "list the built-in presets and exit")
      ->configurable(false);
}

void parse_size(const std::string& text, int& w, int& h) {
  int consumed = 0;
  if (std::sscanf(text.c_str(), "%dx%d%n", &w, &h, &consumed) != 2 ||
      consumed != int(text.size()) || w < 1 || h < 1) {
    throw InputError("--size: '" + text + "' is not WIDTHxHEIGHT with positive integers");
  }
}

glm::dvec3 vec3_of(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

// The whole of `item` as a finite number, or nothing.
std::optional<double> to_number(const std::string& item) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(item, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != item.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<glm::dvec4> parse_background(const std::string& text) {
  if (text.empty()) return std::nullopt;
  std::vector<double> c;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t comma = text.find(',', start);
    const std::optional<double> value =
        to_number(text.substr(start, comma == std::string::npos ? comma : comma - start));
    if (!value || !(*value >= 0.0 && *value <= 1.0)) {
      throw InputError("--background: '" + text + "' is not R,G,B[,A] with values in [0, 1]");
    }
    c.push_back(*value);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (c.size() != 3 && c.size() != 4) {
    throw InputError("--background: '" + text + "' needs 3 or 4 values");
  }
  return glm::dvec4(c[0], c[1], c[2], c.size() == 4 ? c[3] : 1.0);
}

// --iso VALUE:OPACITY:COLOR, COLOR as #rrggbb or r,g,b.
Isosurface parse_isosurface(const std::string& text) {
  const auto c1 = text.find(':');
  const auto c2 = c1 == std::string::npos ? c1 : text.find(':', c1 + 1);
  if (c2 == std::string::npos) {
    throw InputError("--iso: '" + text + "' is not VALUE:OPACITY:COLOR");
  }
  auto number = [&](const std::string& item, const char* what) {
    const std::optional<double> v = to_number(item);
    if (!v) {
      throw InputError("--iso: " + std::string(what) + " '" + item + "' in '" + text +
                       "' is not a number");
    }
    return *v;
  };
  Isosurface iso;
  iso.value = number(text.substr(0, c1), "value");
  iso.opacity = number(text.substr(c1 + 1, c2 - c1 - 1), "opacity");
  if (iso.opacity < 0.0 || iso.opacity > 1.0) {
    throw InputError("--iso: opacity " + text.substr(c1 + 1, c2 - c1 - 1) + " in '" + text +
                     "' is outside [0, 1]");
  }
  iso.rgb = parse_color(text.substr(c2 + 1), "--iso " + text);
  return iso;
}

// --light DX,DY,DZ[:COLOR][:INTENSITY][:camera|world]; the direction points
// towards the light, in camera space (x right, y up, z towards the viewer)
// unless `world` is given.
Light parse_light(const std::string& text) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto colon = text.find(':', start);
    parts.push_back(text.substr(start, colon == std::string::npos ? colon : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  const std::string usage =
      "--light: '" + text + "' is not DX,DY,DZ[:COLOR][:INTENSITY][:camera|world]";
  Light light;
  double xyz[3];
  int used = 0;
  if (std::sscanf(parts[0].c_str(), "%lf,%lf,%lf%n", &xyz[0], &xyz[1], &xyz[2], &used) != 3 ||
      used != int(parts[0].size())) {
    throw InputError(usage);
  }
  light.direction = {xyz[0], xyz[1], xyz[2]};
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    if (p == "camera" || p == "world") {
      light.camera_relative = p == "camera";
    } else if (p.find(',') != std::string::npos || (!p.empty() && p[0] == '#')) {
      light.rgb = parse_color(p, "--light " + text);
    } else if (const std::optional<double> v = to_number(p)) {
      light.intensity = *v;
    } else {
      throw InputError(usage);
    }
  }
  return light;
}

// Without --tf: the built-in fields get the look of the paper's figures,
// other volumes the generic default. With --iso and no --tf, none.
TransferFunction default_transfer_function(const Volume& volume, bool continuous) {
  if (!continuous) return TransferFunction::isosurfaces_only({});
  if (volume.field() && volume.field()->kind == FieldKind::Coulomb) {
    // Figure 1(c): a red isosurface around each charge and a blue one
    // enclosing them, over a faint haze.
    return TransferFunction({{0.0, {0.55, 0.65, 1.0}}}, {{0.0, 0.0}, {0.08, 0.6}, {0.3, 0.0}},
                            {{2.4, 0.35, {0.15, 0.3, 1.0}}, {5.0, 0.55, {1.0, 0.15, 0.1}}});
  }
  return TransferFunction::default_for_volume();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int run(const Options& o) {
  if (o.list_devices) {
    const auto devices = list_devices();
    if (devices.empty()) std::cout << "no OpenCL platform found\n";
    for (const DeviceInfo& d : devices) {
      std::cout << d.platform_index << "." << d.device_index << "  " << d.platform_name << " / "
                << d.device_name << "  (" << to_string(d.type) << ", " << d.version << ", "
                << d.compute_units << " compute units, " << (d.global_mem_bytes >> 20) << " MiB)\n";
    }
    return 0;
  }
  if (o.list_presets) {
    for (const PresetInfo& p : builtin_presets())
      std::cout << p.name << "  " << p.description << "\n";
    return 0;
  }

  RenderSettings settings;
  parse_size(o.size, settings.width, settings.height);
  settings.integral = parse_integral(o.integral);
  settings.classification = parse_classification(o.classification);
  settings.table_size = o.table_size;
  settings.iso_peak_width = o.iso_width;
  settings.silhouette = parse_silhouette(o.silhouette);
  settings.shading = parse_shading(o.shading);
  for (const std::string& text : o.lights) settings.lights.push_back(parse_light(text));
  settings.ambient = o.ambient;
  settings.specular = parse_color(o.specular, "--specular");
  settings.shininess = o.shininess;
  settings.field_evaluation = parse_field_evaluation(o.field);
  settings.step_voxels = o.step;
  settings.termination_opacity = o.termination;
  settings.rays_per_item = o.rays_per_item;
  settings.empty_space_skipping = !o.no_skipping;
  settings.validate();

  Camera camera;
  if (o.projection == "perspective") {
    camera.projection = Projection::Perspective;
  } else if (o.projection == "orthographic") {
    camera.projection = Projection::Orthographic;
  } else {
    throw InputError("--projection: '" + o.projection +
                     "' is not one of perspective, orthographic");
  }
  camera.azimuth_deg = o.azimuth;
  camera.elevation_deg = o.elevation;
  camera.zoom = o.zoom;
  camera.fov_deg = o.fov;
  if (!o.eye.empty() || !o.look_at.empty()) {
    if (o.eye.empty() || o.look_at.empty()) {
      throw InputError("--eye and --look-at must be given together");
    }
    camera.explicit_eye = true;
    camera.eye = vec3_of(o.eye);
    camera.look_at = vec3_of(o.look_at);
    if (!o.up.empty()) camera.up = vec3_of(o.up);
  }
  camera.validate();
  const std::optional<glm::dvec4> background = parse_background(o.background);

  Volume volume = load_volume(o);
  if (o.spacing_scale != 1.0) volume = volume.scaled(o.spacing_scale);
  const std::optional<TransferFunction> chosen = chosen_transfer_function(o);
  TransferFunction tf = chosen ? *chosen : default_transfer_function(volume, o.isos.empty());
  if (!o.isos.empty()) {
    // --iso adds to the file's isosurfaces; without --tf only they render.
    std::vector<Isosurface> all = chosen ? tf.isosurfaces() : std::vector<Isosurface>{};
    for (const std::string& text : o.isos) all.push_back(parse_isosurface(text));
    tf = chosen ? tf.with_isosurfaces(all) : TransferFunction::isosurfaces_only(all);
  }
  // Timing runs write an image only when asked to.
  const bool write_output = o.frames == 0 || o.output_given;
  if (o.turntable > 0 && (o.frames > 0 || !o.slice.empty())) {
    throw InputError("--turntable: cannot be combined with --frames or --slice");
  }
  if (write_output && o.turntable == 0) check_image_path(o.output);

  if (!o.slice.empty()) {
    // A slice view with isolines, drawn on the CPU; no device needed.
    SliceSettings ss;
    const auto colon = o.slice.find(':');
    const std::string axis = o.slice.substr(0, colon);
    const std::optional<double> pos = colon == std::string::npos
                                          ? std::optional<double>(0.5)
                                          : to_number(o.slice.substr(colon + 1));
    if ((axis != "x" && axis != "y" && axis != "z") || !pos) {
      throw InputError("--slice: '" + o.slice +
                       "' is not AXIS[:POSITION] (x, y or z; position in [0, 1])");
    }
    ss.axis = axis[0] - 'x';
    ss.position = *pos;
    ss.isolines = o.isolines;
    ss.width = settings.width;
    ss.height = settings.height;
    ss.field_evaluation = settings.field_evaluation;
    write_image(o.output, render_slice(volume, tf, ss), std::nullopt, cli::metadata_for(o.scene));
    return 0;
  }

  Device device(DeviceSelector{
      o.device, o.device_type.empty()
                    ? std::nullopt
                    : std::optional(parse_device_type(o.device_type, "--device-type"))});
  Renderer renderer(device);
  renderer.set_volume(volume);
  renderer.set_transfer_function(tf);

  if (o.turntable > 0) {
    cli::render_turntable(renderer, camera, settings, {o.turntable, o.fps, o.quiet, o.output},
                          o.scene, background);
    return 0;
  }
  Image image = renderer.render(camera, settings);  // also warms the program cache
  if (o.frames > 0) {
    std::vector<double> kernel_ms, wall_ms;
    for (int f = 0; f < o.frames; ++f) {
      const auto t0 = std::chrono::steady_clock::now();
      image = renderer.render(camera, settings);
      const auto t1 = std::chrono::steady_clock::now();
      kernel_ms.push_back(renderer.last_stats().kernel_ms);
      wall_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    const double med = median(kernel_ms);
    const auto samples = renderer.last_stats().samples;
    nlohmann::json j = {{"frames", o.frames},
                        {"render_ms_median", med},
                        {"render_ms_min", *std::min_element(kernel_ms.begin(), kernel_ms.end())},
                        {"wall_ms_median", median(wall_ms)},
                        {"samples", samples},
                        {"msamples_per_s", double(samples) / (med * 1e3)},
                        {"device", device.description()},
                        {"width", settings.width},
                        {"height", settings.height},
                        {"integral", to_string(settings.integral)},
                        {"classification", to_string(settings.classification)},
                        {"volume", o.volume}};
    std::cout << j.dump() << std::endl;
  }
  if (write_output) write_image(o.output, image, background, cli::metadata_for(o.scene));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // The library's warnings (e.g. a rotated grid) on stderr, "PATH: warning: ...".
  set_log_callback([](const LogMessage& m) { std::cerr << to_string(m) << '\n'; });
  Options o;
  CLI::App app{"clrender: scale-invariant volume rendering (Kraus 2005) with OpenCL"};
  app.add_option("--volume", o.volume,
                 "volume file (.nrrd, .nhdr, .nii, .nii.gz, .mhd, .mha; raw with --raw-dims) or "
                 "builtin:NAME[:N] (" +
                     std::string("coulomb, marschner-lobb, hydrogen, sphere, ramp)"))
      ->capture_default_str();
  app.add_option("--tf", o.tf_path,
                 "transfer-function JSON file: clrender's or a ParaView preset (FILE#Name picks "
                 "one from a list; a scene may hold it inline)");
  add_format_options(app, o);
  app.add_option("--integral", o.integral, "scale-invariant | standard")->capture_default_str();
  app.add_option("--classification", o.classification, "preintegrated | post")
      ->capture_default_str();
  app.add_option("--table-size", o.table_size, "pre-integration table resolution n (2..4096)")
      ->capture_default_str();
  app.add_option("--iso", o.isos,
                 "isosurface VALUE:OPACITY:COLOR (data units; #rrggbb or r,g,b); repeatable");
  app.add_option("--iso-width", o.iso_width,
                 "standard integral: an isosurface becomes an attenuation peak this wide "
                 "(fraction of the domain)")
      ->capture_default_str();
  app.add_option("--field", o.field,
                 "grid | analytic: sample a built-in field's grid, or evaluate it in the kernel")
      ->capture_default_str();
  app.add_option("--silhouette", o.silhouette, "off | exact | approx (scale-invariant only)")
      ->capture_default_str();
  app.add_option("--shading", o.shading, "none | phong | transmissive")->capture_default_str();
  app.add_option("--light", o.lights,
                 "light DX,DY,DZ[:COLOR][:INTENSITY][:camera|world], towards the light; "
                 "repeatable (default: one headlight)");
  app.add_option("--ambient", o.ambient, "ambient intensity")->capture_default_str();
  app.add_option("--specular", o.specular, "specular colour r,g,b or #rrggbb")
      ->capture_default_str();
  app.add_option("--shininess", o.shininess, "specular exponent")->capture_default_str();
  app.add_option("--step", o.step, "sampling distance in voxels")->capture_default_str();
  app.add_option("--size", o.size, "image size WxH")->capture_default_str();
  app.add_option("--termination", o.termination, "early ray termination opacity (1 = off)")
      ->capture_default_str();
  app.add_option("--rays-per-item", o.rays_per_item,
                 "rays each work-item marches as vector lanes: 1, 4, 8, 16 (0 = 16 on CPUs, 1 "
                 "elsewhere)")
      ->capture_default_str();
  app.add_option("--slice", o.slice,
                 "draw the slice AXIS[:POSITION] (x|y|z, fraction of the box, default 0.5) with "
                 "isolines instead of rendering");
  app.add_option("--isolines", o.isolines, "slice view: equidistant isolines over the domain")
      ->capture_default_str();
  app.add_option("--title", o.title,
                 "a label for the scene (kept in scene files; used by the gallery)");
  app.add_flag("--no-empty-space-skipping", o.no_skipping,
               "march every segment (skipping empty macro-cells changes no pixel)");
  app.add_option("--projection", o.projection, "perspective | orthographic")->capture_default_str();
  app.add_option("--azimuth", o.azimuth, "orbit azimuth, degrees")->capture_default_str();
  app.add_option("--elevation", o.elevation, "orbit elevation, degrees")->capture_default_str();
  app.add_option("--zoom", o.zoom, "zoom factor")->capture_default_str();
  app.add_option("--fov", o.fov, "vertical field of view, degrees")->capture_default_str();
  app.add_option("--eye", o.eye, "explicit eye X,Y,Z (world)")->delimiter(',')->expected(3);
  app.add_option("--look-at", o.look_at, "explicit look-at X,Y,Z")->delimiter(',')->expected(3);
  app.add_option("--up", o.up, "explicit up X,Y,Z")->delimiter(',')->expected(3);
  app.add_option("--spacing-scale", o.spacing_scale,
                 "multiply spacing and origin by K (the same data, K times larger)")
      ->capture_default_str();
  app.add_option("--background", o.background, "composite PNG output over R,G,B[,A]");
  app.add_option("--device", o.device, "OpenCL device name substring (env CLRENDER_DEVICE)");
  app.add_option("--device-type", o.device_type,
                 "cpu | gpu | accelerator (env CLRENDER_DEVICE_TYPE)");
  app.add_flag("--list-devices", o.list_devices, "list OpenCL devices and exit")
      ->configurable(false);
  CLI::Option* output =
      app.add_option("-o,--output", o.output,
                     "output image (.png, .exr, .tif; with --turntable also .gif)")
          ->capture_default_str();
  app.add_option("--frames", o.frames, "render N timed frames and print a JSON line")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--turntable", o.turntable,
                 "render N frames turning about the up axis (numbered files, and an animated "
                 "GIF)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--fps", o.fps, "turntable GIF frame rate")->capture_default_str();
  app.add_flag("--quiet", o.quiet, "no progress bar or notes")->configurable(false);
  const std::string scene = clrender::cli::find_scene_argument(argc, argv);
  const auto config =
      std::make_shared<clrender::cli::JsonSceneConfig>(std::filesystem::path(scene).parent_path());
  app.config_formatter(config);
  try {
    clrender::cli::use_scene_of_image(scene, *config);
  } catch (const std::exception& e) {
    std::cerr << "clrender: " << e.what() << std::endl;
    return 2;
  }
  app.set_config("--scene", "",
                 "read flags from a JSON scene file, or the scene an image records (flags given "
                 "here override it)");
  app.allow_config_extras(CLI::config_extras_mode::error);  // a typo is an error
  std::string save_scene;
  app.add_option("--save-scene", save_scene, "write this render's flags as a JSON scene file")
      ->configurable(false);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    if (!scene.empty() &&
        (dynamic_cast<const CLI::FileError*>(&e) || dynamic_cast<const CLI::ConversionError*>(&e) ||
         dynamic_cast<const CLI::ConfigError*>(&e))) {
      const std::string extra = "INI was not able to parse ";  // CLI11's words for it
      if (what.rfind(extra, 0) == 0) what = "unknown key '" + what.substr(extra.size()) + "'";
      what = scene + ": " + what;
    }
    std::cerr << "clrender: " << what << " (see --help)" << std::endl;
    return 2;
  }
  o.output_given = output->count() > 0;
  o.scene = nlohmann::ordered_json::parse(app.config_to_str(true, false));  // absolute paths
  o.scene.erase("output");
  if (!save_scene.empty()) {
    // Checked before rendering, like the image path: a render whose scene
    // cannot be saved is not started.
    const std::filesystem::path dir = std::filesystem::path(save_scene).parent_path();
    const std::string folder = dir.empty() ? "." : dir.string();
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec) || ::access(folder.c_str(), W_OK) != 0) {
      std::cerr << "clrender: --save-scene: cannot write " << save_scene << " (folder " << folder
                << " does not exist or is not writable)" << std::endl;
      return 1;
    }
  }
  try {
    const int status = run(o);
    if (status == 0 && !save_scene.empty()) {
      // Every flag, defaults included, so the file alone reproduces the
      // render; written after it, so a failed render leaves no scene either.
      const std::filesystem::path dir = std::filesystem::path(save_scene).parent_path();
      config->set_write_dir(dir.empty() ? "." : dir);
      // Written beside the target and renamed, so a failure leaves no partial file.
      const std::string temporary = save_scene + ".tmp-" + std::to_string(::getpid());
      std::ofstream out(temporary);
      out << app.config_to_str(true, false);
      out.close();
      std::error_code ec;
      if (out.fail() || (std::filesystem::rename(temporary, save_scene, ec), ec)) {
        std::filesystem::remove(temporary, ec);
        throw InputError("--save-scene: cannot write " + save_scene);
      }
    }
    return status;
  } catch (const std::exception& e) {
    std::string msg = e.what();
    std::cerr << "clrender: " << msg << std::endl;
    return 1;
  }
}
