// The scene format (docs/scene_format.md): one table of keys, each with how
// its text is read into a Scene and how the Scene writes it back. The JSON
// reader, the writer, the CLI's flags and --help all go through the table.
#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/scene.hpp>
#include <functional>

#include "scene/scene_internal.hpp"

namespace clrender {
namespace scene_detail {

namespace {

using K = SceneKey::Kind;

// Keys of one value with a text form, a number form, an integer form.
KeyDef text_key(const char* name, const char* help,
                std::function<void(Scene&, const std::string&, const std::string&)> set,
                std::function<std::optional<std::string>(const Scene&)> get) {
  return {{name, K::Value, help, "TEXT", {}},
          [set](Scene& s, const Texts& v, const std::string& label, const std::string&) {
            set(s, v[0], label);
          },
          [get](const Scene& s, const std::string&) -> std::optional<Json> {
            const std::optional<std::string> text = get(s);
            if (!text) return std::nullopt;
            return Json(*text);
          }};
}

// A key whose value is one of `choices`: its help is `before`, the choices
// as "a | b | c", then `after`.
KeyDef choice_key(const char* name, const std::string& before, std::vector<std::string> choices,
                  const std::string& after,
                  std::function<void(Scene&, const std::string&, const std::string&)> set,
                  std::function<std::optional<std::string>(const Scene&)> get) {
  std::string listed;
  for (const std::string& c : choices) listed += (listed.empty() ? "" : " | ") + c;
  KeyDef k = text_key(name, (before + listed + after).c_str(), std::move(set), std::move(get));
  k.key.choices = std::move(choices);
  return k;
}

template <typename Field>
KeyDef number_key(const char* name, const char* help, Field field) {
  return {{name, K::Value, help, "FLOAT", {}},
          [field](Scene& s, const Texts& v, const std::string& label, const std::string&) {
            field(s) = key_number(v[0], label);
          },
          [field](const Scene& s, const std::string&) -> std::optional<Json> {
            return json_number(field(s));
          }};
}

template <typename Field>
KeyDef int_key(const char* name, const char* help, Field field, bool zero_is_off = false) {
  return {
      {name, K::Value, help, "INT", {}},
      [field, zero_is_off](Scene& s, const Texts& v, const std::string& label, const std::string&) {
        const int n = key_int(v[0], label);
        if (zero_is_off && n < 0) throw InputError(label + ": " + v[0] + " is negative");
        field(s) = n;
      },
      [field, zero_is_off](const Scene& s, const std::string&) -> std::optional<Json> {
        const int n = field(s);
        if (zero_is_off && n == 0) return std::nullopt;
        return n;
      }};
}

template <typename Field>
KeyDef vec3_key(const char* name, const char* help, Field field, bool makes_explicit) {
  return {{name, K::Vector3, help, "FLOAT", {}},
          [field, makes_explicit](Scene& s, const Texts& v, const std::string& label,
                                  const std::string&) {
            field(s) = key_vec3(v, label);
            if (makes_explicit) s.camera.explicit_eye = true;
          },
          [field](const Scene& s, const std::string&) -> std::optional<Json> {
            if (!s.camera.explicit_eye) return std::nullopt;
            return vec3_json(field(s));
          }};
}

template <typename Item, typename Field>
KeyDef list_key(const char* name, const char* help, Field field,
                Item (*parse)(const std::string&, const std::string&),
                std::string (*text)(const Item&)) {
  return {{name, K::List, help, "TEXT", {}},
          [field, parse](Scene& s, const Texts& v, const std::string& label, const std::string&) {
            std::vector<Item> items;
            for (const std::string& t : v) items.push_back(parse(t, label));
            field(s) = std::move(items);
          },
          [field, text](const Scene& s, const std::string&) -> std::optional<Json> {
            const auto& items = field(s);
            if (items.empty()) return std::nullopt;
            Json a = Json::array();
            for (const Item& item : items) a.push_back(text(item));
            return a;
          }};
}

std::optional<std::string> unless_empty(const std::string& s) {
  return s.empty() ? std::nullopt : std::optional<std::string>(s);
}

// The format's keys in the order the CLI has always listed its flags (and so
// written them).

}  // namespace

std::vector<KeyDef> key_table() {
  std::vector<KeyDef> t;
  t.push_back({{"volume", K::Value,
                "volume file (.nrrd, .nhdr, .nii, .nii.gz, .mhd, .mha; raw with --raw-dims), "
                "a DICOM folder or file, or builtin:NAME[:N] (coulomb, marschner-lobb, hydrogen, "
                "sphere, ramp)",
                "TEXT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string& dir) {
                 if (is_builtin(v[0])) parse_builtin(v[0], label);  // a bad name fails here
                 s.volume.spec = resolve(v[0], dir);
               },
               [](const Scene& s, const std::string& rel) -> std::optional<Json> {
                 return Json(path_out(s.volume.spec, rel));
               }});
  t.push_back({{"tf", K::Value,
                "transfer-function JSON file: clrender's or a ParaView preset (FILE#Name picks "
                "one from a list; a scene may hold it inline)",
                "TEXT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string& dir) {
                 const bool inline_tf = is_inline(v[0]);
                 // Inline: refused here, as a file is when it is read.
                 if (inline_tf) (void)parse_transfer_function(v[0], label + " (inline)");
                 s.tf.inline_json = inline_tf ? v[0] : "";
                 s.tf.path = inline_tf ? "" : resolve(v[0], dir);
               },
               [](const Scene& s, const std::string& rel) -> std::optional<Json> {
                 if (!s.tf.inline_json.empty()) {
                   Json j = Json::parse(s.tf.inline_json, nullptr, false);
                   return j.is_discarded() ? Json(s.tf.inline_json) : j;
                 }
                 if (s.tf.path.empty()) return std::nullopt;
                 return Json(path_out(s.tf.path, rel));
               }});
  t.push_back({{"raw-dims", K::Vector3, "raw volume: X,Y,Z samples (x fastest)", "INT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 const Texts parts = v.size() == 1 ? split(v[0], ',') : v;
                 if (parts.size() != 3) throw InputError(label + ": needs 3 integers X,Y,Z");
                 s.volume.raw_dims = glm::ivec3(key_int(parts[0], label), key_int(parts[1], label),
                                                key_int(parts[2], label));
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (!s.volume.raw_dims) return std::nullopt;
                 const glm::ivec3 d = *s.volume.raw_dims;
                 return Json{d.x, d.y, d.z};
               }});
  t.push_back(choice_key(
      "raw-type", "raw volume: ",
      {"int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32",
       "float64"},
      "",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.volume.raw_type = parse_sample_type(v, label);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.volume.raw_type)); }));
  t.push_back(choice_key(
      "raw-endian", "raw volume: ", {"little", "big"}, "",
      [](Scene& s, const std::string& v, const std::string& label) {
        if (v != "little" && v != "big") {
          throw InputError(label + ": '" + v + "' is not little or big");
        }
        s.volume.raw_byte_order = v == "big" ? ByteOrder::Big : ByteOrder::Little;
      },
      [](const Scene& s) {
        return std::optional<std::string>(s.volume.raw_byte_order == ByteOrder::Big ? "big"
                                                                                    : "little");
      }));
  t.push_back({{"raw-spacing", K::Vector3, "raw volume: spacing SX,SY,SZ (1,1,1)", "FLOAT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 s.volume.raw_spacing = key_vec3(v, label);
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (!s.volume.raw_spacing) return std::nullopt;
                 return vec3_json(*s.volume.raw_spacing);
               }});
  t.push_back(text_key(
      "series", "DICOM: the SeriesInstanceUID to read from a folder holding several",
      [](Scene& s, const std::string& v, const std::string&) { s.volume.series = v; },
      [](const Scene& s) { return unless_empty(s.volume.series); }));
  {
    KeyDef preset = text_key(
        "tf-preset", "built-in transfer function (see --list-presets)",
        [](Scene& s, const std::string& v, const std::string&) { s.tf.preset = v; },
        [](const Scene& s) { return unless_empty(s.tf.preset); });
    for (const PresetInfo& p : builtin_presets()) preset.key.choices.push_back(p.name);
    t.push_back(std::move(preset));
  }
  t.push_back(choice_key(
      "integral", "", {"scale-invariant", "standard"}, "",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.integral = parse_integral(v);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.integral)); }));
  t.push_back(choice_key(
      "blend", "", {"composite", "max", "min", "average"},
      ": the volume-rendering integral, or the field's "
      "maximum, minimum or mean along each ray (EXR gets a value channel)",
      [](Scene& s, const std::string& v, const std::string&) { s.settings.blend = parse_blend(v); },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.blend)); }));
  t.push_back(choice_key(
      "classification", "", {"preintegrated", "post"}, "",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.classification = parse_classification(v);
      },
      [](const Scene& s) {
        return std::optional<std::string>(to_string(s.settings.classification));
      }));
  t.push_back(int_key(
      "table-size", "pre-integration table resolution n (2..4096)",
      [](auto& s) -> auto& { return s.settings.table_size; }));
  t.push_back(list_key<Isosurface>(
      "iso", "isosurface VALUE:OPACITY:COLOR (data units; #rrggbb or r,g,b); repeatable",
      [](auto& s) -> auto& { return s.tf.iso; }, parse_isosurface, isosurface_text));
  t.push_back(number_key(
      "iso-width",
      "standard integral: an isosurface becomes an attenuation peak this wide "
      "(fraction of the domain)",
      [](auto& s) -> auto& { return s.settings.iso_peak_width; }));
  t.push_back(choice_key(
      "field", "", {"grid", "analytic"},
      ": sample a built-in field's grid, or evaluate it in the kernel",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.field_evaluation = parse_field_evaluation(v);
      },
      [](const Scene& s) {
        return std::optional<std::string>(to_string(s.settings.field_evaluation));
      }));
  t.push_back(choice_key(
      "silhouette", "", {"off", "exact", "approx"}, " (scale-invariant only)",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.silhouette = parse_silhouette(v);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.silhouette)); }));
  t.push_back(choice_key(
      "shading", "", {"none", "phong", "transmissive"}, "",
      [](Scene& s, const std::string& v, const std::string&) {
        s.settings.shading = parse_shading(v);
      },
      [](const Scene& s) { return std::optional<std::string>(to_string(s.settings.shading)); }));
  t.push_back(list_key<Light>(
      "light",
      "light DX,DY,DZ[:COLOR][:INTENSITY][:camera|world], towards the "
      "light; repeatable (default: one headlight)",
      [](auto& s) -> auto& { return s.settings.lights; }, parse_light, light_text));
  t.push_back(number_key(
      "ambient", "ambient intensity", [](auto& s) -> auto& { return s.settings.ambient; }));
  t.push_back(text_key(
      "specular", "specular colour r,g,b or #rrggbb",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.settings.specular = parse_color(v, label);
      },
      [](const Scene& s) { return std::optional<std::string>(color_text(s.settings.specular)); }));
  t.push_back(number_key(
      "shininess", "specular exponent", [](auto& s) -> auto& { return s.settings.shininess; }));
  t.push_back(number_key(
      "step", "sampling distance in voxels",
      [](auto& s) -> auto& { return s.settings.step_voxels; }));
  t.push_back(text_key(
      "size", "image size WxH",
      [](Scene& s, const std::string& v, const std::string& label) {
        parse_size(v, label, s.settings.width, s.settings.height);
      },
      [](const Scene& s) {
        return std::optional<std::string>(std::to_string(s.settings.width) + "x" +
                                          std::to_string(s.settings.height));
      }));
  t.push_back(number_key(
      "termination", "early ray termination opacity (1 = off)",
      [](auto& s) -> auto& { return s.settings.termination_opacity; }));
  {
    KeyDef clip = list_key<ClipPlane>(
        "clip",
        "clipping plane NX,NY,NZ,D: keep the half-space NX x + NY y + NZ z <= D (world); "
        "repeatable, at most 6",
        [](auto& s) -> auto& { return s.settings.clip_planes; }, parse_clip_plane,
        clip_plane_text);
    clip.set = [set = clip.set](Scene& s, const Texts& v, const std::string& label,
                                const std::string& dir) {
      if (v.size() > std::size_t(kMaxClipPlanes)) {
        throw InputError(label + ": " + std::to_string(v.size()) + " planes, at most " +
                         std::to_string(kMaxClipPlanes));
      }
      set(s, v, label, dir);
    };
    t.push_back(std::move(clip));
  }
  t.push_back(text_key(
      "crop", "crop box X0,X1,Y0,Y1,Z0,Z1: keep only this world-space box",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.settings.crop = parse_crop(v, label);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (!s.settings.crop) return std::nullopt;
        return crop_text(*s.settings.crop);
      }));
  t.push_back(number_key(
      "depth-threshold",
      "EXR depth channel Z: where a ray's opacity first reaches this, in (0, 1]",
      [](auto& s) -> auto& { return s.settings.depth_threshold; }));
  // Tuning: how the render is computed, not what it shows.
  t.push_back(int_key(
      "rays-per-item",
      "rays each work-item marches as vector lanes: 1, 4, 8, 16 (0 = 16 on "
      "CPUs, 1 elsewhere)",
      [](auto& s) -> auto& { return s.tuning.rays_per_item; }));
  t.push_back(choice_key(
      "voxel-layout", "", {"linear", "blocked"},
      ": the device's voxels in the volume's order (a CPU reads them in "
      "place) or in blocks of 32^3 cells (a copy of 1.1x; big volumes march faster)",
      [](Scene& s, const std::string& v, const std::string&) {
        s.tuning.voxel_layout = parse_voxel_layout(v);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (s.tuning.voxel_layout == VoxelLayout::Linear) return std::nullopt;
        return std::string(to_string(s.tuning.voxel_layout));
      }));
  t.push_back({{"prefetch-distance", K::Value,
                "segments ahead to prefetch each ray's voxels: 0 off, -1 for the device (4 on "
                "CPUs for volumes of 64 MiB or more, else 0)",
                "INT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 s.tuning.prefetch_distance = key_int(v[0], label);
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (s.tuning.prefetch_distance == -1) return std::nullopt;
                 return s.tuning.prefetch_distance;
               }});
  t.push_back({{"bricks", K::Vector3,
                "split the volume into X,Y,Z bricks, marched one pass each (the same image)",
                "INT", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 const Texts parts = v.size() == 1 ? split(v[0], ',') : v;
                 if (parts.size() != 3) throw InputError(label + ": needs 3 integers X,Y,Z");
                 const glm::ivec3 b(key_int(parts[0], label), key_int(parts[1], label),
                                    key_int(parts[2], label));
                 for (int a = 0; a < 3; ++a) {
                   if (b[a] < 1 || b[a] > kMaxBricksPerAxis) {
                     throw InputError(label + ": " + std::to_string(b[a]) + " bricks along " +
                                      "xyz"[a] + " (must be 1 to " +
                                      std::to_string(kMaxBricksPerAxis) + ")");
                   }
                 }
                 s.tuning.bricks = b;
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 const glm::ivec3 b = s.tuning.bricks;
                 if (b == glm::ivec3(1)) return std::nullopt;
                 return Json{b.x, b.y, b.z};
               }});
  t.push_back(text_key(
      "slice",
      "draw the slice AXIS[:POSITION] (x|y|z, fraction of the box, default 0.5) with isolines "
      "instead of rendering",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.output.slice = parse_slice(v, label);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (!s.output.slice) return std::nullopt;
        return slice_text(*s.output.slice);
      }));
  t.push_back(int_key(
      "isolines", "slice view: equidistant isolines over the domain",
      [](auto& s) -> auto& { return s.output.isolines; }));
  t.push_back(text_key(
      "title", "a label for the scene (kept in scene files; used by the gallery)",
      [](Scene& s, const std::string& v, const std::string&) { s.title = v; },
      [](const Scene& s) { return unless_empty(s.title); }));
  t.push_back({{"no-empty-space-skipping", K::Switch,
                "march every segment (skipping empty macro-cells changes no pixel)", "", {}},
               [](Scene& s, const Texts& v, const std::string& label, const std::string&) {
                 const bool off = v.empty() || key_bool(v[0], label);
                 s.tuning.empty_space_skipping = !off;
               },
               [](const Scene& s, const std::string&) -> std::optional<Json> {
                 if (s.tuning.empty_space_skipping) return std::nullopt;
                 return Json(true);
               }});
  t.push_back(choice_key(
      "projection", "", {"perspective", "orthographic"}, "",
      [](Scene& s, const std::string& v, const std::string& label) {
        if (v != "perspective" && v != "orthographic") {
          throw InputError(label + ": '" + v + "' is not one of perspective, orthographic");
        }
        s.camera.projection =
            v == "perspective" ? Projection::Perspective : Projection::Orthographic;
      },
      [](const Scene& s) {
        return std::optional<std::string>(
            s.camera.projection == Projection::Perspective ? "perspective" : "orthographic");
      }));
  t.push_back(number_key(
      "azimuth", "orbit azimuth, degrees", [](auto& s) -> auto& { return s.camera.azimuth_deg; }));
  t.push_back(number_key(
      "elevation", "orbit elevation, degrees",
      [](auto& s) -> auto& { return s.camera.elevation_deg; }));
  t.push_back(number_key(
      "zoom", "zoom factor", [](auto& s) -> auto& { return s.camera.zoom; }));
  t.push_back(number_key(
      "fov", "vertical field of view, degrees", [](auto& s) -> auto& { return s.camera.fov_deg; }));
  t.push_back(vec3_key(
      "eye", "explicit eye X,Y,Z (world)", [](auto& s) -> auto& { return s.camera.eye; }, true));
  t.push_back(vec3_key(
      "look-at", "explicit look-at X,Y,Z", [](auto& s) -> auto& { return s.camera.look_at; },
      true));
  t.push_back(vec3_key(
      "up", "explicit up X,Y,Z", [](auto& s) -> auto& { return s.camera.up; }, false));
  t.push_back(number_key(
      "spacing-scale", "multiply spacing and origin by K (the same data, K times larger)",
      [](auto& s) -> auto& { return s.volume.spacing_scale; }));
  t.push_back(text_key(
      "background", "composite PNG output over R,G,B[,A]",
      [](Scene& s, const std::string& v, const std::string& label) {
        s.background = parse_background(v, label);
      },
      [](const Scene& s) -> std::optional<std::string> {
        if (!s.background) return std::nullopt;
        return background_text(*s.background);
      }));
  t.push_back(text_key(
      "device",
      "OpenCL device name substring (env CLRENDER_DEVICE); several, comma-separated, render "
      "together (sort-last)",
      [](Scene& s, const std::string& v, const std::string&) { s.output.device = v; },
      [](const Scene& s) { return unless_empty(s.output.device); }));
  t.push_back(choice_key(
      "device-type", "", {"cpu", "gpu", "accelerator"}, " (env CLRENDER_DEVICE_TYPE)",
      [](Scene& s, const std::string& v, const std::string&) { s.output.device_type = v; },
      [](const Scene& s) { return unless_empty(s.output.device_type); }));
  t.push_back(text_key(
      "output", "output image (.png, .exr, .tif; with --turntable also .gif)",
      [](Scene& s, const std::string& v, const std::string&) { s.output.path = v; },
      [](const Scene& s) { return unless_empty(s.output.path); }));
  t.push_back(int_key(
      "sub-devices", "split each device into N sub-devices (device fission) and render on all",
      [](auto& s) -> auto& { return s.output.sub_devices; }, true));
  t.push_back(int_key(
      "frames", "render N timed frames and print a JSON line",
      [](auto& s) -> auto& { return s.output.frames; }, true));
  t.push_back(int_key(
      "turntable",
      "render N frames turning about the up axis (numbered files, and an "
      "animated GIF)",
      [](auto& s) -> auto& { return s.output.turntable; }, true));
  t.push_back(number_key(
      "fps", "turntable GIF frame rate", [](auto& s) -> auto& { return s.output.fps; }));
  return t;
}


}  // namespace scene_detail

using namespace scene_detail;

namespace {

const KeyDef* find_key(const std::vector<KeyDef>& table, const std::string& name) {
  for (const KeyDef& k : table) {
    if (k.key.name == name) return &k;
  }
  return nullptr;
}


}  // namespace

const char* to_string(SceneKey::Kind kind) {
  switch (kind) {
    case SceneKey::Kind::Value:
      return "value";
    case SceneKey::Kind::List:
      return "list";
    case SceneKey::Kind::Vector3:
      return "vector3";
    case SceneKey::Kind::Switch:
      return "switch";
  }
  return "value";
}

std::vector<SceneKey> scene_keys() {
  std::vector<SceneKey> keys;
  for (const KeyDef& k : key_table()) keys.push_back(k.key);
  return keys;
}

void apply_scene_values(Scene& scene, const SceneValues& values, const std::string& base_dir,
                        const std::string& key_prefix) {
  const std::vector<KeyDef> table = key_table();
  const bool explicit_before = scene.camera.explicit_eye;
  bool eye = false, look_at = false;
  for (const auto& [name, texts] : values) {
    const KeyDef* k = find_key(table, name);
    const std::string label = key_prefix + name;
    if (!k) throw InputError("unknown key '" + label + "'");
    if ((k->key.kind == K::Value && texts.size() != 1) ||
        (k->key.kind == K::Switch && texts.size() > 1) ||
        (k->key.kind == K::Vector3 && texts.size() != 1 && texts.size() != 3)) {
      throw InputError(label + ": expects " +
                       (k->key.kind == K::Vector3 ? "3 numbers" : "one value") + ", got " +
                       std::to_string(texts.size()));
    }
    k->set(scene, texts, label, base_dir);
    eye |= name == "eye";
    look_at |= name == "look-at";
  }
  const std::string& p = key_prefix;
  if (eye != look_at && !explicit_before) {
    throw InputError(p + "eye and " + p + "look-at must be given together");
  }
  if (!scene.tf.preset.empty() && (!scene.tf.path.empty() || !scene.tf.inline_json.empty())) {
    throw InputError(p + "tf and " + p + "tf-preset: give one, not both");
  }
  if (scene.volume.raw_spacing && !scene.volume.raw_dims) {
    throw InputError(p + "raw-spacing needs " + p + "raw-dims");
  }
}

std::string scene_value_text(const Scene& scene, const std::string& key) {
  const std::vector<KeyDef> table = key_table();
  const KeyDef* k = find_key(table, key);
  if (!k) throw InputError("unknown key '" + key + "'");
  const std::optional<Json> v = k->get(scene, "");
  if (!v) return "";
  auto text = [](const Json& j) -> std::string {
    if (j.is_string()) return j.get<std::string>();
    if (j.is_boolean()) return j.get<bool>() ? "true" : "false";
    if (j.is_number()) return format_number(j.get<double>());
    return j.dump();
  };
  if (!v->is_array() || key == "tf") return text(*v);
  std::string joined;
  for (const Json& item : *v) joined += (joined.empty() ? "" : ",") + text(item);
  return joined;
}

}  // namespace clrender
