#pragma once
/// \file scene.hpp
/// A whole render as one value: the volume's source, the transfer function's
/// source, the camera, the render settings, the image size and background,
/// and the output options the scene format carries. Read and written as the
/// JSON of docs/scene_format.md, whose keys are the `clrender` command's long
/// flags. Every default of a render lives here once: a default-constructed
/// Scene is the render `clrender` makes without flags.
///
/// Front ends build a Scene and hand it over: the CLI from flags
/// (apply_scene_values), a viewer from a whole JSON document (parse_scene),
/// the gallery and the claims from scene files (read_scene).

#include <clrender/camera.hpp>
#include <clrender/device.hpp>
#include <clrender/io.hpp>
#include <clrender/settings.hpp>
#include <clrender/slice.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace clrender {

/// Grid size of `builtin:NAME` without `:N`.
constexpr int kDefaultBuiltinGrid = 128;

/// Where the volume comes from.
struct VolumeSource {
  /// A file path (.nrrd, .nhdr, .nii, .nii.gz, .mhd, .mha, a DICOM folder
  /// or file; raw with `raw_dims`), or builtin:NAME[:N]. Relative paths are
  /// relative to the working directory (read_scene makes a scene file's
  /// relative to it).
  std::string spec = "builtin:coulomb";
  std::string series;  ///< DICOM: the SeriesInstanceUID to read (ReadOptions::series)
  std::optional<glm::ivec3> raw_dims;  ///< set: `spec` is a headerless raw file of this layout
  SampleType raw_type = SampleType::UInt8;
  ByteOrder raw_byte_order = ByteOrder::Little;
  std::optional<glm::dvec3> raw_spacing;  ///< raw only; unset: 1, 1, 1
  double spacing_scale = 1.0;             ///< spacing and origin times this (Volume::scaled)
};

/// Where the transfer function comes from: at most one of `path`,
/// `inline_json` and `preset`; none gives the default for the volume (see
/// load_transfer_function). `iso` is added to its isosurfaces.
struct TransferFunctionSource {
  std::string path;         ///< a transfer-function file, FILE.json[#Name]
  std::string inline_json;  ///< the same JSON written inline in the scene
  std::string preset;       ///< a built-in preset (builtin_presets())
  std::vector<Isosurface> iso;
};

/// The slice view (`slice`): the slice normal to `axis` (0 = x, 1 = y, 2 = z)
/// at `position` (a fraction of the box) with isolines, instead of a render.
struct SliceView {
  int axis = 2;
  double position = 0.5;
};

/// What the `clrender` command does with the scene. Other front ends may
/// ignore it; it is part of the scene so that a scene file round-trips.
struct SceneOutput {
  std::string path = "clrender.png";  ///< `output`: the image (relative to the working directory)
  std::optional<SliceView> slice;
  int isolines = SliceSettings{}.isolines;  ///< slice view: isolines over the domain
  int turntable = 0;                        ///< frames of a turn about the up axis; 0 = one image
  double fps = 10.0;                        ///< of the turntable's GIF
  int frames = 0;                           ///< timed frames to render; 0 = none
  /// DeviceSelector names, comma-separated for several devices (sort-last,
  /// one Renderer over them all), and the type; open_devices.
  std::string device, device_type;
  int sub_devices = 0;  ///< >1: split each device into this many (device fission)
};

struct Scene {
  std::string title;  ///< a label (the gallery's captions)
  VolumeSource volume;
  TransferFunctionSource tf;
  Camera camera;
  RenderSettings settings;  ///< `width` x `height` is the image size
  RenderTuning tuning;      ///< how it is computed (keys rays-per-item, no-empty-space-skipping)
  /// PNG (and GIF) output composited over this colour; unset: straight alpha.
  std::optional<glm::dvec4> background;
  SceneOutput output;

  /// Throws InputError naming the bad setting (settings, camera, slice).
  void validate() const;
};

/// One key of the scene format, the CLI flag `--NAME` of the same value.
struct SceneKey {
  enum class Kind {
    Value,    ///< one value
    List,     ///< repeatable (an array in JSON): a new list replaces the old one
    Vector3,  ///< three numbers (an array in JSON, X,Y,Z on the command line)
    Switch,   ///< a boolean (a flag without a value on the command line)
  };
  std::string name;
  Kind kind;
  std::string help;
  std::string value_type;  ///< what one value is, for help texts: FLOAT, INT or TEXT
  /// The values the key takes, where it takes one of a few (integral:
  /// scale-invariant, standard), in the order menus list them; empty for
  /// free values. The help text lists them; the viewer's menus come from here.
  std::vector<std::string> choices;
};

/// "value", "list", "vector3", "switch".
const char* to_string(SceneKey::Kind kind);

/// The format's keys, in the order scene_to_json writes them.
std::vector<SceneKey> scene_keys();

/// Values for keys in their text form (a flag's value, or a JSON scalar as
/// text): {"azimuth", {"30"}}, {"iso", {"5:0.55:#ff2600", ...}}, {"eye",
/// {"1", "2", "3"}}, {"no-empty-space-skipping", {"true"}}.
using SceneValues = std::vector<std::pair<std::string, std::vector<std::string>>>;

/// Sets each key of `values` in `scene`, later keys over earlier ones (a
/// list replaces the whole list). Relative paths are taken relative to
/// `base_dir` (empty: left relative to the working directory). Throws
/// InputError naming the key as `key_prefix` + name ("--azimuth" for flags)
/// on an unknown key or a bad value, and when the result is inconsistent
/// (an eye without a look-at, tf and tf-preset both, raw-spacing without
/// raw-dims).
void apply_scene_values(Scene& scene, const SceneValues& values, const std::string& base_dir = "",
                        const std::string& key_prefix = "");

/// The value of `key` in `scene` as apply_scene_values reads it (empty when
/// the scene has none), e.g. for a flag's default in --help.
std::string scene_value_text(const Scene& scene, const std::string& key);

/// A scene from JSON text (docs/scene_format.md). `source_name` names it in
/// errors; relative paths are relative to `base_dir`. The scene is
/// validated. Throws InputError, one line: "SOURCE: KEY: fault".
Scene parse_scene(const std::string& json, const std::string& source_name,
                  const std::string& base_dir);

/// A scene file, or the scene an image (.png, .exr, .tif, .tiff) records in
/// its metadata; relative paths relative to the file's folder.
Scene read_scene(const std::string& path);

struct SceneWriteOptions {
  /// Paths (volume, tf) relative to this folder; empty: absolute paths.
  std::string relative_to;
  /// Every key that has a value, defaults included (so a later change of a
  /// default leaves the scene as it was); false: only keys whose value
  /// differs from a default Scene's.
  bool defaults = true;
  bool pretty = true;       ///< indented, one key a line (else one compact line)
  bool output_path = true;  ///< write `output` (image metadata does not)
};

/// The scene as the format's JSON; parse_scene reads it back to an equal
/// scene. Keys whose default is "none" or "off" (tf, iso, light, eye,
/// background, frames, turntable, ...) are written only when set.
std::string scene_to_json(const Scene& scene, const SceneWriteOptions& options = {});

/// Writes scene_to_json(scene) with paths relative to the file's folder, to
/// a temporary file beside it and renamed, so a failure leaves no partial
/// file. Throws InputError when it cannot.
void write_scene(const std::string& path, const Scene& scene);

/// The scene's volume: builtin:NAME[:N], a raw file, or a file by extension;
/// then spacing_scale.
Volume load_volume(const Scene& scene);

/// The grid load_volume(scene) gives (dims, spacing and origin after
/// spacing_scale, the stored type), from the file's header alone, where
/// the format lets a box of it be read on its own (load_volume_part): raw
/// files, NRRD with raw encoding in one data file and uncompressed NIfTI
/// of the types kept as stored, unscaled (read_volume_grid);
/// std::nullopt where it does not (built-in fields, gzip and other
/// encodings, converted or scaled types, MetaImage, DICOM): a caller must
/// then load the whole. Throws InputError for a file whose header
/// load_volume refuses. Warnings are left to load_volume_part.
std::optional<VolumeGrid> volume_grid(const Scene& scene);

/// The voxels of `box` (indices of volume_grid's grid, aligned as
/// Volume::part demands) of the volume load_volume(scene) gives, as a
/// Volume::part equal to it voxel for voxel, with the same geometry and
/// type: read with offset reads (pread) of only the box's bytes, one per
/// contiguous run of the file. Throws InputError (one line naming the file
/// and the fault, e.g. a file shorter than its header says) and for scenes
/// volume_grid refuses.
Volume load_volume_part(const Scene& scene, VoxelBox box);

/// The scene's transfer function with its `iso` added. Without a path,
/// inline JSON or preset: the built-in fields get the look of the paper's
/// figures (Coulomb: Figure 1(c)), other volumes
/// TransferFunction::default_for_volume(); with `iso` and none of those,
/// only the isosurfaces.
TransferFunction load_transfer_function(const Scene& scene, const Volume& volume);

/// The slice view's settings (its image size and field evaluation from the
/// scene's settings).
SliceSettings slice_settings(const Scene& scene);

/// The devices the scene names: one per comma-separated name of
/// `output.device` (an empty name: the default choice), of type
/// `output.device_type`, each split into `output.sub_devices` sub-devices
/// when that is above 1. Render on them all with MultiDeviceRenderer
/// (sort_last.hpp), or let a SceneSession (session.hpp) open them.
std::vector<Device> open_devices(const Scene& scene);

/// Frame `k` of an `n`-frame turntable: the camera turned by 360 k / n
/// degrees about its up axis (an orbit camera's azimuth; an explicit eye
/// about its look-at point).
Camera turntable_camera(const Camera& camera, int k, int n);

}  // namespace clrender
