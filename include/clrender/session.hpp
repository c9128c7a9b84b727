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

#include <clrender/cluster.hpp>
#include <clrender/device.hpp>
#include <clrender/image.hpp>
#include <clrender/renderer.hpp>
#include <clrender/scene.hpp>
#include <clrender/sort_last.hpp>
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
/// One timed frame (SceneSession::time_frames).
struct FrameTiming {
  double wall_ms = 0.0;       ///< the render, on this process (over a cluster: from a barrier)
  double kernel_ms = 0.0;     ///< RenderStats::kernel_ms (over a cluster: summed over the ranks)
  std::uint64_t samples = 0;  ///< RenderStats::samples (the same)
  /// Over a cluster: the slowest rank's time marching and waiting for rays,
  /// and the bytes of rays every rank handed on.
  double march_ms_max = 0.0, wait_ms_max = 0.0;
  std::uint64_t bytes_sent = 0;
};

struct SceneSessionOptions {
  /// Volumes kept loaded, most recent first (the viewer keeps 2, so two
  /// tabs on two volumes do not reload on every frame). At least 1.
  int kept_volumes = 1;
  /// Render over the ranks of this cluster (sort-last, one brick a rank,
  /// each rank holding only its part of the volume and marching it on the
  /// first device the scene names): every rank makes the same calls with
  /// the same scenes, and rank 0 gets the images. Null: this process alone.
  std::shared_ptr<Cluster> cluster;
  /// With a cluster: rank 0 leads, announcing every call to the other
  /// ranks, which follow() it (the viewer: only rank 0 serves). False:
  /// every rank makes the calls itself (a script or command run by mpirun
  /// on every rank).
  bool lead = false;
};

class SceneSession {
 public:
  using Options = SceneSessionOptions;

  /// Opens the devices each scene names, with `open`, when they change.
  explicit SceneSession(DeviceOpener open = open_scene_devices);
  SceneSession(DeviceOpener open, Options options);
  /// Renders on these devices whatever the scenes' device keys say.
  explicit SceneSession(std::vector<std::shared_ptr<Device>> devices, Options options = {});
  /// A leading session tells its followers to stop.
  ~SceneSession();
  SceneSession(SceneSession&&) noexcept;
  SceneSession& operator=(SceneSession&&) noexcept;

  /// A volume given by the caller (an array from Python) instead of the
  /// scenes' volume source; their spacing-scale still applies. nullopt: the
  /// scenes' source again. The next commit takes it. Over a cluster every
  /// rank gives the same volume (and crops its part of it).
  void set_volume(std::optional<Volume> volume);
  /// The next commit reloads the transfer function (its file changed).
  void reload_transfer_function();

  /// Validates `scene` and loads what changed (the volume, the transfer
  /// function); no device is touched. Throws InputError (one line) and
  /// leaves the session as it was (over a cluster: every rank throws the
  /// same error).
  void commit(const Scene& scene);

  /// commit(scene), then its image: the slice view (output.slice, drawn on
  /// the CPU; no device; not over a cluster), else a render on the scene's
  /// devices with the volume and transfer function uploaded where they
  /// changed. Over a cluster: the image on rank 0, nullopt elsewhere.
  std::optional<Image> render(const Scene& scene);

  /// The scene's turntable (output.turntable = n frames): frame k is the
  /// scene with its camera turned by 360 k / n degrees about its up axis
  /// (turntable_camera) and no turntable, handed to `each` with its image
  /// as it is rendered (over a cluster: on rank 0; the others render).
  void render_turntable(
      const Scene& scene,
      const std::function<void(int k, const Scene& frame, const Image& image)>& each);

  /// `frames` renders of `scene`, timed (the first render, which builds
  /// the programs, is the caller's); over a cluster every rank starts each
  /// frame together. `last`: the last image (over a cluster, rank 0's).
  std::vector<FrameTiming> time_frames(const Scene& scene, int frames,
                                       std::optional<Image>* last = nullptr);

  /// A follower (a rank other than 0 of a leading session's cluster): does
  /// what rank 0's session is asked, until it is destroyed. Waits without
  /// a bound between calls (the viewer may sit idle).
  void follow();

  /// The histogram of the volume's values: `bins` counts of voxels over
  /// [value_min, value_max] (the top value in the last bin), of the whole
  /// volume also over a cluster (each rank counts the voxels its brick
  /// owns; every rank calls it, or a leading session's followers do).
  std::vector<std::uint64_t> histogram(int bins);

  /// After a commit: the volume and transfer function it holds (over a
  /// cluster, this rank's part of the volume, with the whole's ranges).
  const Volume& volume() const;
  const TransferFunction& transfer_function() const;
  /// Bumped by every commit that changed the volume, the transfer function
  /// (ANARI-style timestamps: a front end caches what it derives from them,
  /// a histogram or the viewer's state message, under these).
  std::uint64_t volume_version() const;
  std::uint64_t transfer_function_version() const;
  /// Whether the volume was given (set_volume) rather than loaded.
  bool volume_given() const;

  /// The last render's statistics (zero for a slice view; over a cluster,
  /// kernel time and samples summed over the ranks).
  const RenderStats& last_stats() const;
  /// Over a cluster: this rank's part of the last frame, and whether each
  /// rank read its own box of the volume (else rank 0 sent them).
  const SortLastTiming& last_timing() const;
  bool box_reads() const;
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
