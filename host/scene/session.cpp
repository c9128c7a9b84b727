// The scene session (include/clrender/session.hpp): the one place where a
// Scene becomes loaded volumes, a transfer function, open devices and a
// renderer holding them, each redone only when the keys deciding it change;
// in one process, or over the ranks of a Cluster.
#include <algorithm>
#include <chrono>
#include <clrender/error.hpp>
#include <clrender/session.hpp>
#include <clrender/slice.hpp>
#include <cstdint>
#include <cstdlib>
#include <utility>

#include "render/bricks.hpp"
#include "scene/distributed.hpp"

namespace clrender {
namespace {

// The text of the scene keys that decide a resource: `take` copies them
// from `s` into a default scene, whose compact JSON in the scene format
// (every other key at its default, which is not written; absolute paths)
// is the resource's key.
template <typename Take>
std::string keys_text(const Scene& s, Take take) {
  Scene probe;
  take(probe, s);
  SceneWriteOptions o;
  o.defaults = false;
  o.pretty = false;
  o.output_path = false;
  return scene_to_json(probe, o);
}

// What load_volume reads.
std::string volume_key(const Scene& s) {
  return keys_text(s, [](Scene& p, const Scene& s) { p.volume = s.volume; });
}

// What load_transfer_function reads besides the volume.
std::string transfer_function_key(const Scene& s) {
  return keys_text(s, [](Scene& p, const Scene& s) { p.tf = s.tf; });
}

// What decides a rank's box of the volume besides the volume: the brick
// grid and the ghost layer (from the step; sort_last_box).
std::string part_key(const Scene& s) {
  return keys_text(s, [](Scene& p, const Scene& s) {
    p.tuning.bricks = s.tuning.bricks;
    p.settings.step_voxels = s.settings.step_voxels;
    p.settings.field_evaluation = s.settings.field_evaluation;
  });
}

// What open_devices reads: the device keys, and the environment variables
// a device choice falls back to when they are empty (DeviceSelector).
std::string device_key(const Scene& s) {
  std::string key = keys_text(s, [](Scene& p, const Scene& s) {
    p.output.device = s.output.device;
    p.output.device_type = s.output.device_type;
    p.output.sub_devices = s.output.sub_devices;
  });
  for (const char* name : {"CLRENDER_DEVICE", "CLRENDER_DEVICE_TYPE"}) {
    const char* v = std::getenv(name);
    key += '\n' + std::string(v ? v : "");
  }
  return key;
}

// A leading session's announcements to its followers: what to do, then the
// scene's JSON.
enum class Call : std::uint64_t { Stop = 0, Commit, Render, ReloadTransferFunction, Histogram };

// Counts of the voxels [lo, hi) of `v` (grid indices) into `counts` bins
// over [vmin, vmax].
void count_values(const Volume& v, glm::ivec3 lo, glm::ivec3 hi, std::vector<double>& counts) {
  const double vmin = v.value_min(), vmax = v.value_max();
  const int bins = int(counts.size());
  const double scale = vmax > vmin ? bins / (vmax - vmin) : 0.0;
  for (int k = lo.z; k < hi.z; ++k) {
    for (int j = lo.y; j < hi.y; ++j) {
      for (int i = lo.x; i < hi.x; ++i) {
        const int b = int((v.voxel(i, j, k) - vmin) * scale);
        counts[std::size_t(std::clamp(b, 0, bins - 1))] += 1.0;
      }
    }
  }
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
  Cluster* cluster = nullptr;  // options.cluster, when over ranks

  // The volume given from outside, by generation (set_volume).
  std::optional<Volume> given;
  std::uint64_t given_generation = 0;

  // Loaded volumes by key, most recent first; volumes[0] is the session's.
  // Over a cluster each is this rank's part.
  struct Loaded {
    std::string key;
    std::shared_ptr<const Volume> volume;
    std::uint64_t version = 0;
    glm::ivec3 grid{1};  // over a cluster: the bricks, one a rank
    bool box_reads = true;
  };
  std::vector<Loaded> volumes;
  std::uint64_t next_volume_version = 1;

  std::optional<TransferFunction> tf;
  std::string tf_key;  // with the volume version it was made for
  std::uint64_t tf_version = 0;

  // The devices and the renderer on them, and what it was last handed:
  // all of them sort-last in this process, or this rank's first.
  std::string devices_key;
  std::vector<std::shared_ptr<Device>> devices;
  std::optional<MultiDeviceRenderer> local;
  std::optional<Renderer> ranked;
  std::uint64_t uploaded_volume = 0, uploaded_tf = 0;  // versions; 0: none

  RenderStats stats;
  SortLastTiming timing;
  SessionCounters counters;

  bool leads() const { return cluster && options.lead && cluster->rank() == 0; }

  // Runs `phase` on every rank of the cluster (each throws the first
  // failure), or here.
  void together(const std::function<void()>& phase) {
    if (cluster) {
      cluster->agree(phase);
    } else {
      phase();
    }
  }

  void announce(Call call, const Scene* scene, std::uint64_t value = 0) {
    if (!leads()) return;
    std::string text = scene ? scene_to_json(*scene) : "";
    std::uint64_t header[3] = {std::uint64_t(call), text.size(), value};
    cluster->broadcast(header, sizeof header, 0);
    if (!text.empty()) cluster->broadcast(text.data(), text.size(), 0);
  }

  std::vector<std::uint64_t> histogram(int bins) {
    if (volumes.empty()) throw Error("SceneSession::histogram: nothing committed yet");
    if (bins < 1) throw Error("SceneSession::histogram: " + std::to_string(bins) + " bins");
    const Loaded& loaded = volumes.front();
    const Volume& v = *loaded.volume;
    // The voxels this process counts: all, or those its brick owns (the
    // bricks' owned voxels partition the grid; ghost layers overlap).
    glm::ivec3 lo(0), hi = v.dims();
    if (cluster) {
      const detail::Brick b =
          detail::split_bricks(v.dims(), loaded.grid, 0).at(std::size_t(cluster->rank()));
      for (int a = 0; a < 3; ++a) {
        lo[a] = b.open_lo[a] ? 0 : b.own_lo[a];
        hi[a] = b.open_hi[a] ? v.dims()[a] : b.own_hi[a];
      }
    }
    std::vector<double> counts(std::size_t(bins), 0.0);
    count_values(v, lo, hi, counts);
    if (cluster) cluster->all_reduce(counts, Reduction::Sum);
    return std::vector<std::uint64_t>(counts.begin(), counts.end());
  }

  std::string current_volume_key(const Scene& s) const {
    std::string key = given ? "given " + std::to_string(given_generation) + " " +
                                  scene_value_text(s, "spacing-scale")
                            : volume_key(s);
    if (cluster) key += '\n' + part_key(s);
    return key;
  }

  Loaded load(const Scene& s, const std::string& key) {
    if (cluster) {
      detail::DistributedVolume d = detail::load_distributed_volume(s, *cluster, given);
      return {key, std::make_shared<const Volume>(std::move(d.part)), next_volume_version++,
              d.grid, d.box_reads};
    }
    Volume v = given ? (s.volume.spacing_scale == 1.0 ? *given : given->scaled(s.volume.spacing_scale))
                     : load_volume(s);
    return {key, std::make_shared<const Volume>(std::move(v)), next_volume_version++};
  }

  void commit(const Scene& scene) {
    together([&] { scene.validate(); });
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
      next = load(scene, vkey);
      ++counters.volume_loads;
    }
    // The default transfer function depends on the volume.
    const std::string tkey = transfer_function_key(scene) + '\n' + std::to_string(next.version);
    std::optional<TransferFunction> next_tf;
    if (tkey != tf_key || !tf) {
      together([&] { next_tf = load_transfer_function(scene, *next.volume); });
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

  // The devices (opened where the scene's device keys changed) with the
  // session's volume and transfer function set.
  void prepare_devices(const Scene& scene) {
    const std::string dkey = fixed_devices ? "" : device_key(scene);
    if ((!local && !ranked) || dkey != devices_key) {
      local.reset();
      ranked.reset();
      devices.clear();
      devices_key.clear();
      std::vector<std::shared_ptr<Device>> opened;
      together([&] {
        opened = open(scene);
        if (opened.empty()) throw Error("SceneSession: the device opener gave no device");
      });
      if (cluster) {
        opened.resize(1);  // one device a rank, the first the scene names
        ranked.emplace(*opened[0]);
      } else {
        std::vector<Device*> pointers;
        for (const auto& d : opened) pointers.push_back(d.get());
        local.emplace(pointers);
      }
      devices = std::move(opened);
      devices_key = dkey;
      uploaded_volume = uploaded_tf = 0;
      ++counters.device_opens;
    }
    const Loaded& v = volumes.front();
    if (uploaded_volume != v.version) {
      uploaded_volume = 0;
      if (local) local->set_volume(*v.volume);
      if (ranked) ranked->set_volume(*v.volume);
      uploaded_volume = v.version;
      ++counters.volume_uploads;
    }
    if (uploaded_tf != tf_version) {
      uploaded_tf = 0;
      if (local) local->set_transfer_function(*tf);
      if (ranked) ranked->set_transfer_function(*tf);
      uploaded_tf = tf_version;
      ++counters.transfer_function_sets;
    }
  }

  // One frame over the cluster's ranks: rank r marches brick r.
  std::optional<Image> render_over_ranks(const Scene& scene) {
    const Loaded& v = volumes.front();
    const int rank = cluster->rank();
    SortLastPlan plan;
    together([&] { plan = plan_sort_last(*v.volume, scene.camera, scene.settings, v.grid); });
    std::vector<int> owner(std::size_t(cluster->size()));
    for (std::size_t b = 0; b < owner.size(); ++b) owner[b] = int(b);
    RenderTuning tuning = scene.tuning;
    tuning.bricks = v.grid;
    std::optional<Image> image;
    if (rank == 0) image = sort_last_image(scene.settings);
    try {
      timing = march_sort_last(*ranked, rank, owner, plan, scene.camera, scene.settings, tuning,
                               cluster->rays(), image ? &*image : nullptr);
    } catch (const std::exception& e) {
      // The other ranks wait for this one's rays: end them all.
      cluster->abort(e.what());
    }
    std::vector<double> sums = {timing.kernel_ms, double(timing.samples)};
    cluster->all_reduce(sums, Reduction::Sum);
    stats = RenderStats{};
    stats.kernel_ms = sums[0];
    stats.samples = std::uint64_t(sums[1]);
    stats.bricks = v.grid;
    return image;
  }

  std::optional<Image> render(const Scene& scene) {
    commit(scene);
    if (scene.output.slice) {
      if (cluster) throw InputError("slice: not over several ranks (one image a render)");
      stats = RenderStats{};
      return render_slice(*volumes.front().volume, *tf, slice_settings(scene));
    }
    prepare_devices(scene);
    std::optional<Image> image;
    if (cluster) {
      image = render_over_ranks(scene);
    } else {
      image = local->render(scene.camera, scene.settings, scene.tuning);
      stats = local->last_stats();
    }
    ++counters.renders;
    if (stats.table_rebuilt) ++counters.table_builds;
    return image;
  }
};

SceneSession::SceneSession(DeviceOpener open) : SceneSession(std::move(open), Options{}) {}

SceneSession::SceneSession(DeviceOpener open, Options options) : impl_(std::make_unique<Impl>()) {
  if (!open) throw Error("SceneSession: no device opener");
  impl_->open = std::move(open);
  impl_->options = std::move(options);
  impl_->cluster = impl_->options.cluster.get();
}

SceneSession::SceneSession(std::vector<std::shared_ptr<Device>> devices, Options options)
    : impl_(std::make_unique<Impl>()) {
  if (devices.empty()) throw Error("SceneSession: no device");
  // The same devices for every scene: the device keys are not looked at.
  impl_->open = [devices](const Scene&) { return devices; };
  impl_->fixed_devices = true;
  impl_->options = std::move(options);
  impl_->cluster = impl_->options.cluster.get();
}

SceneSession::~SceneSession() {
  if (!impl_) return;
  try {
    impl_->announce(Call::Stop, nullptr);
  } catch (...) {
    // The followers are gone already; nothing to tell.
  }
}

SceneSession::SceneSession(SceneSession&&) noexcept = default;
SceneSession& SceneSession::operator=(SceneSession&&) noexcept = default;

void SceneSession::set_volume(std::optional<Volume> volume) {
  if (impl_->leads()) throw Error("SceneSession::set_volume: a leading session has no given volume");
  impl_->given = std::move(volume);
  ++impl_->given_generation;
}

void SceneSession::reload_transfer_function() {
  impl_->announce(Call::ReloadTransferFunction, nullptr);
  impl_->tf_key.clear();
}

void SceneSession::commit(const Scene& scene) {
  impl_->announce(Call::Commit, &scene);
  impl_->commit(scene);
}

std::optional<Image> SceneSession::render(const Scene& scene) {
  impl_->announce(Call::Render, &scene);
  return impl_->render(scene);
}

void SceneSession::render_turntable(
    const Scene& scene,
    const std::function<void(int k, const Scene& frame, const Image& image)>& each) {
  const int n = scene.output.turntable;
  for (int k = 0; k < n; ++k) {
    Scene frame = scene;
    frame.camera = turntable_camera(scene.camera, k, n);
    frame.output.turntable = 0;
    const std::optional<Image> image = render(frame);
    if (image) each(k, frame, *image);
  }
}

std::vector<FrameTiming> SceneSession::time_frames(const Scene& scene, int frames,
                                                   std::optional<Image>* last) {
  Cluster* cluster = impl_->cluster;
  std::vector<FrameTiming> out;
  for (int f = 0; f < frames; ++f) {
    if (cluster) cluster->barrier();
    const auto t0 = std::chrono::steady_clock::now();
    std::optional<Image> image = render(scene);
    FrameTiming t;
    t.wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    t.kernel_ms = last_stats().kernel_ms;
    t.samples = last_stats().samples;
    if (cluster) {
      const SortLastTiming& mine = last_timing();
      std::vector<double> maxima = {mine.march_ms, mine.wait_ms};
      cluster->all_reduce(maxima, Reduction::Max);
      std::vector<double> sent = {double(mine.bytes_sent)};
      cluster->all_reduce(sent, Reduction::Sum);
      t.march_ms_max = maxima[0];
      t.wait_ms_max = maxima[1];
      t.bytes_sent = std::uint64_t(sent[0]);
    }
    out.push_back(t);
    if (last) *last = std::move(image);
  }
  return out;
}

void SceneSession::follow() {
  Impl& s = *impl_;
  if (!s.cluster || !s.options.lead || s.cluster->rank() == 0) {
    throw Error("SceneSession::follow: only ranks other than 0 of a leading session follow");
  }
  for (;;) {
    std::uint64_t header[3] = {0, 0, 0};
    s.cluster->wait_broadcast(header, sizeof header, 0);
    const Call call = Call(header[0]);
    if (call == Call::Stop) return;
    std::string text(header[1], '\0');
    if (!text.empty()) s.cluster->broadcast(text.data(), text.size(), 0);
    try {
      if (call == Call::ReloadTransferFunction) {
        s.tf_key.clear();
        continue;
      }
      if (call == Call::Histogram) {
        (void)s.histogram(int(header[2]));
        continue;
      }
      const Scene scene = parse_scene(text, "the scene from rank 0", "");
      if (call == Call::Commit) s.commit(scene);
      if (call == Call::Render) (void)s.render(scene);
    } catch (const std::exception&) {
      // Every rank met the same error (the calls agree); rank 0 reports it.
    }
  }
}

std::vector<std::uint64_t> SceneSession::histogram(int bins) {
  impl_->announce(Call::Histogram, nullptr, std::uint64_t(bins));
  return impl_->histogram(bins);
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

const SortLastTiming& SceneSession::last_timing() const { return impl_->timing; }

bool SceneSession::box_reads() const {
  return impl_->volumes.empty() || impl_->volumes.front().box_reads;
}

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
