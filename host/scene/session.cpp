// The scene session (include/clrender/session.hpp): the one place where a
// Scene becomes loaded volumes, a transfer function, open devices and a
// renderer holding them, each redone only when the keys deciding it change.
#include <clrender/error.hpp>
#include <clrender/session.hpp>
#include <clrender/slice.hpp>
#include <cstdlib>
#include <utility>

namespace clrender {
namespace {

// The text of the scene keys that decide a resource: the scene format's
// compact JSON of a scene holding only them (every other key at its
// default, which is not written), absolute paths.
std::string keys_text(const Scene& probe) {
  SceneWriteOptions o;
  o.defaults = false;
  o.pretty = false;
  o.output_path = false;
  return scene_to_json(probe, o);
}

// What load_volume reads.
std::string volume_key(const Scene& s) {
  Scene probe;
  probe.volume = s.volume;
  return keys_text(probe);
}

// What load_transfer_function reads besides the volume.
std::string transfer_function_key(const Scene& s) {
  Scene probe;
  probe.tf = s.tf;
  return keys_text(probe);
}

// What open_devices reads: the device keys, and the environment variables
// a device choice falls back to when they are empty (DeviceSelector).
std::string device_key(const Scene& s) {
  Scene probe;
  probe.output.device = s.output.device;
  probe.output.device_type = s.output.device_type;
  probe.output.sub_devices = s.output.sub_devices;
  std::string key = keys_text(probe);
  for (const char* name : {"CLRENDER_DEVICE", "CLRENDER_DEVICE_TYPE"}) {
    const char* v = std::getenv(name);
    key += '\n' + std::string(v ? v : "");
  }
  return key;
}

}  // namespace

std::vector<std::shared_ptr<Device>> open_scene_devices(const Scene& scene) {
  std::vector<std::shared_ptr<Device>> out;
  for (Device& d : open_devices(scene)) out.push_back(std::make_shared<Device>(std::move(d)));
  return out;
}

std::string scene_metadata_json(const Scene& scene) {
  SceneWriteOptions options;
  options.pretty = false;
  options.output_path = false;
  return scene_to_json(scene, options);
}

struct SceneSession::Impl {
  DeviceOpener open;
  bool fixed_devices = false;  // the same devices whatever the scene names
  Options options;

  // The volume given from outside, by generation (set_volume).
  std::optional<Volume> given;
  std::uint64_t given_generation = 0;

  // Loaded volumes by key, most recent first; volumes[0] is the session's.
  struct Loaded {
    std::string key;
    std::shared_ptr<const Volume> volume;
    std::uint64_t version = 0;
  };
  std::vector<Loaded> volumes;
  std::uint64_t next_volume_version = 1;

  std::optional<TransferFunction> tf;
  std::string tf_key;  // with the volume version it was made for
  std::uint64_t tf_version = 0;

  // The devices and the renderer on them, and what it was last handed.
  std::string devices_key;
  std::vector<std::shared_ptr<Device>> devices;
  std::optional<Renderer> renderer;
  std::uint64_t uploaded_volume = 0, uploaded_tf = 0;  // versions; 0: none

  RenderStats stats;
  SessionCounters counters;

  std::string current_volume_key(const Scene& s) const {
    if (given) {
      return "given " + std::to_string(given_generation) + " " +
             scene_value_text(s, "spacing-scale");
    }
    return volume_key(s);
  }

  Volume load(const Scene& s) const {
    if (!given) return load_volume(s);
    const double k = s.volume.spacing_scale;
    return k == 1.0 ? *given : given->scaled(k);
  }

  void commit(const Scene& scene) {
    scene.validate();
    // Both are loaded before either is kept, so a failure leaves the
    // session as it was.
    const std::string vkey = current_volume_key(scene);
    std::size_t found = volumes.size();
    for (std::size_t i = 0; i < volumes.size(); ++i) {
      if (volumes[i].key == vkey) found = i;
    }
    Loaded next;
    if (found < volumes.size()) {
      next = volumes[found];
    } else {
      next = {vkey, std::make_shared<const Volume>(load(scene)), next_volume_version++};
      ++counters.volume_loads;
    }
    // The default transfer function depends on the volume.
    const std::string tkey = transfer_function_key(scene) + '\n' + std::to_string(next.version);
    std::optional<TransferFunction> next_tf;
    if (tkey != tf_key || !tf) {
      next_tf = load_transfer_function(scene, *next.volume);
      ++counters.transfer_function_loads;
    }
    if (found < volumes.size()) volumes.erase(volumes.begin() + long(found));
    volumes.insert(volumes.begin(), std::move(next));
    const std::size_t keep = std::size_t(std::max(1, options.kept_volumes));
    if (volumes.size() > keep) volumes.resize(keep);
    if (next_tf) {
      tf = std::move(next_tf);
      tf_key = tkey;
      ++tf_version;
    }
  }

  Renderer& prepare_renderer(const Scene& scene) {
    const std::string dkey = fixed_devices ? "" : device_key(scene);
    if (!renderer || dkey != devices_key) {
      renderer.reset();
      devices.clear();
      devices_key.clear();
      std::vector<std::shared_ptr<Device>> opened = open(scene);
      std::vector<Device*> pointers;
      for (const auto& d : opened) pointers.push_back(d.get());
      renderer.emplace(pointers);
      devices = std::move(opened);
      devices_key = dkey;
      uploaded_volume = uploaded_tf = 0;
      ++counters.device_opens;
    }
    const Loaded& v = volumes.front();
    if (uploaded_volume != v.version) {
      uploaded_volume = 0;
      renderer->set_volume(*v.volume);
      uploaded_volume = v.version;
      ++counters.volume_uploads;
    }
    if (uploaded_tf != tf_version) {
      uploaded_tf = 0;
      renderer->set_transfer_function(*tf);
      uploaded_tf = tf_version;
      ++counters.transfer_function_sets;
    }
    return *renderer;
  }
};

SceneSession::SceneSession(DeviceOpener open) : SceneSession(std::move(open), Options{}) {}

SceneSession::SceneSession(DeviceOpener open, Options options) : impl_(std::make_unique<Impl>()) {
  if (!open) throw Error("SceneSession: no device opener");
  impl_->open = std::move(open);
  impl_->options = options;
}

SceneSession::SceneSession(std::vector<std::shared_ptr<Device>> devices, Options options)
    : impl_(std::make_unique<Impl>()) {
  if (devices.empty()) throw Error("SceneSession: no device");
  impl_->options = options;
  // The same devices for every scene: the device keys are not looked at.
  impl_->open = [devices](const Scene&) { return devices; };
  impl_->fixed_devices = true;
}

SceneSession::~SceneSession() = default;
SceneSession::SceneSession(SceneSession&&) noexcept = default;
SceneSession& SceneSession::operator=(SceneSession&&) noexcept = default;

void SceneSession::set_volume(std::optional<Volume> volume) {
  impl_->given = std::move(volume);
  ++impl_->given_generation;
}

void SceneSession::reload_transfer_function() { impl_->tf_key.clear(); }

void SceneSession::commit(const Scene& scene) { impl_->commit(scene); }

Renderer& SceneSession::renderer(const Scene& scene) {
  impl_->commit(scene);
  return impl_->prepare_renderer(scene);
}

Image SceneSession::render(const Scene& scene) {
  Impl& s = *impl_;
  s.commit(scene);
  if (scene.output.slice) {
    s.stats = RenderStats{};
    return render_slice(*s.volumes.front().volume, *s.tf, slice_settings(scene));
  }
  Renderer& r = s.prepare_renderer(scene);
  Image image = r.render(scene.camera, scene.settings, scene.tuning);
  s.stats = r.last_stats();
  ++s.counters.renders;
  if (s.stats.table_rebuilt) ++s.counters.table_builds;
  return image;
}

const Volume& SceneSession::volume() const {
  if (impl_->volumes.empty()) throw Error("SceneSession::volume: nothing committed yet");
  return *impl_->volumes.front().volume;
}

const TransferFunction& SceneSession::transfer_function() const {
  if (!impl_->tf) throw Error("SceneSession::transfer_function: nothing committed yet");
  return *impl_->tf;
}

std::uint64_t SceneSession::volume_version() const {
  return impl_->volumes.empty() ? 0 : impl_->volumes.front().version;
}

std::uint64_t SceneSession::transfer_function_version() const { return impl_->tf_version; }

bool SceneSession::volume_given() const { return bool(impl_->given); }

const RenderStats& SceneSession::last_stats() const { return impl_->stats; }

const SessionCounters& SceneSession::counters() const { return impl_->counters; }

std::string SceneSession::device_description() const {
  std::string names;
  for (const auto& d : impl_->devices) names += (names.empty() ? "" : ", ") + d->description();
  return names;
}

std::string SceneSession::metadata_json(const Scene& scene) const {
  if (!impl_->given) return scene_metadata_json(scene);
  // A volume from outside has no source a scene could name.
  Scene recorded = scene;
  recorded.volume = VolumeSource{};
  recorded.volume.spec.clear();
  recorded.volume.spacing_scale = scene.volume.spacing_scale;
  return scene_metadata_json(recorded);
}

}  // namespace clrender
