#pragma once
/// \file session.hpp
/// A scene session: what every front end (the `clrender` command, the
/// viewer's render thread, the Python module) does between "here is a
/// Scene" and "here is its image", written once.
///
/// A session takes whole Scenes, one after another, and brings its
/// resources to each (commit): it loads the volume only when the keys that
/// decide it change, the transfer function only when its keys or the volume
/// change, opens the devices only when the device keys change, and hands the
/// renderer only what is new, which then rebuilds only the tables whose
/// inputs changed. So a new camera costs one kernel launch, a new transfer
/// function a table build, a new volume a load and an upload. A failed
/// commit (a missing file, a bad transfer function) leaves the session as it
/// was.
///
/// Change detection has one scheme: each resource is decided by a set of
/// scene keys, and their text in the scene format (scene_to_json of a scene
/// holding only them) is the resource's key. A key added to the format is
/// counted without anyone remembering to.

#include <clrender/device.hpp>
#include <clrender/image.hpp>
#include <clrender/renderer.hpp>
#include <clrender/scene.hpp>
#include <clrender/transfer_function.hpp>
#include <clrender/volume.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace clrender {

/// What a session did since it was made (the tests count loads with it).
struct SessionCounters {
  long volume_loads = 0;             ///< volumes read (or a given one rescaled)
  long volume_uploads = 0;           ///< Renderer::set_volume calls
  long transfer_function_loads = 0;  ///< transfer functions read or made
  long transfer_function_sets = 0;   ///< Renderer::set_transfer_function calls
  long device_opens = 0;             ///< times the devices were (re)opened
  long table_builds = 0;             ///< renders that rebuilt their pre-integration table
  long renders = 0;                  ///< images rendered on a device
};

/// Opens the devices a scene names (SceneOutput's device keys). The session
/// keeps what it returns alive while it renders on it.
using DeviceOpener = std::function<std::vector<std::shared_ptr<Device>>(const Scene& scene)>;

/// The default opener: open_devices(scene), each held by a shared_ptr.
std::vector<std::shared_ptr<Device>> open_scene_devices(const Scene& scene);

/// The scene as an image of it records it (image metadata, which
/// `clrender --scene IMAGE` renders again): compact JSON with absolute paths,
/// every key, without the output's own name.
std::string scene_metadata_json(const Scene& scene);

/// See the file comment. Not thread-safe: one thread at a time (front ends
/// that share one lock it, as the Python module does).
struct SceneSessionOptions {
  /// Volumes kept loaded, most recent first (the viewer keeps 2, so two
  /// tabs on two volumes do not reload on every frame). At least 1.
  int kept_volumes = 1;
};

class SceneSession {
 public:
  using Options = SceneSessionOptions;

  /// Opens the devices each scene names, with `open`, when they change.
  explicit SceneSession(DeviceOpener open = open_scene_devices);
  SceneSession(DeviceOpener open, Options options);
  /// Renders on these devices whatever the scenes' device keys say.
  explicit SceneSession(std::vector<std::shared_ptr<Device>> devices, Options options = {});
  ~SceneSession();
  SceneSession(SceneSession&&) noexcept;
  SceneSession& operator=(SceneSession&&) noexcept;

  /// A volume given by the caller (an array from Python) instead of the
  /// scenes' volume source; their spacing-scale still applies. nullopt: the
  /// scenes' source again. The next commit takes it.
  void set_volume(std::optional<Volume> volume);
  /// The next commit reloads the transfer function (its file changed).
  void reload_transfer_function();

  /// Validates `scene` and loads what changed (the volume, the transfer
  /// function); no device is touched. Throws InputError (one line) and
  /// leaves the session as it was.
  void commit(const Scene& scene);

  /// commit(scene), then its image: the slice view (output.slice, drawn on
  /// the CPU; no device), else a render on the scene's devices with the
  /// volume and transfer function uploaded where they changed.
  Image render(const Scene& scene);

  /// commit(scene), then the renderer on the scene's devices with the
  /// session's volume and transfer function set: for what render() does
  /// not cover (begin_march and march, say). Valid until the next call.
  Renderer& renderer(const Scene& scene);

  /// After a commit: the volume and transfer function it holds.
  const Volume& volume() const;
  const TransferFunction& transfer_function() const;
  /// Bumped by every commit that changed the volume, the transfer function
  /// (ANARI-style timestamps: a front end caches what it derives from them,
  /// a histogram or the viewer's state message, under these).
  std::uint64_t volume_version() const;
  std::uint64_t transfer_function_version() const;
  /// Whether the volume was given (set_volume) rather than loaded.
  bool volume_given() const;

  /// The last render's statistics (zero for a slice view).
  const RenderStats& last_stats() const;
  const SessionCounters& counters() const;
  /// "platform / device" of each device, comma-separated ("" before the first render).
  std::string device_description() const;

  /// The scene as its images record it: scene_metadata_json, with the
  /// volume source cleared when the volume was given (no file names it).
  std::string metadata_json(const Scene& scene) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace clrender
