// The viewer's render thread (render_worker.hpp).
#include "render_worker.hpp"

#include <chrono>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/renderer.hpp>
#include <clrender/slice.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

namespace clrender::serve {
namespace {

using Json = nlohmann::json;

std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

std::string number_key(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Everything load_volume reads.
std::string volume_key(const Scene& s) {
  const VolumeSource& v = s.volume;
  std::string key = v.spec + '\x1f' + v.series + '\x1f' + number_key(v.spacing_scale);
  if (v.raw_dims) {
    key += '\x1f' + std::to_string(v.raw_dims->x) + ',' + std::to_string(v.raw_dims->y) + ',' +
           std::to_string(v.raw_dims->z) + '\x1f' + std::to_string(int(v.raw_type)) + '\x1f' +
           std::to_string(int(v.raw_byte_order));
    if (v.raw_spacing) {
      key += '\x1f' + number_key(v.raw_spacing->x) + ',' + number_key(v.raw_spacing->y) + ',' +
             number_key(v.raw_spacing->z);
    }
  }
  return key;
}

// Everything load_transfer_function reads besides the volume.
std::string tf_key(const Scene& s) {
  std::string key = s.tf.path + '\x1f' + s.tf.inline_json + '\x1f' + s.tf.preset;
  for (const Isosurface& iso : s.tf.iso) {
    key += '\x1f' + number_key(iso.value) + ':' + number_key(iso.opacity) + ':' +
           number_key(iso.rgb.r) + ',' + number_key(iso.rgb.g) + ',' + number_key(iso.rgb.b);
  }
  return key;
}

std::string metadata_text(const Scene& scene) {
  SceneWriteOptions options;
  options.pretty = false;
  options.output_path = false;
  return scene_to_json(scene, options);
}

Json vec3(const glm::dvec3& v) { return Json::array({v.x, v.y, v.z}); }

}  // namespace

std::string transfer_function_json(const TransferFunction& tf, double vmin, double vmax) {
  const auto [lo, hi] = tf.domain_or(vmin, vmax);
  Json colors = Json::array(), attenuation = Json::array(), isos = Json::array();
  for (const ColorPoint& c : tf.color_points()) {
    colors.push_back(Json::array({c.x, c.rgb.r, c.rgb.g, c.rgb.b}));
  }
  for (const AttenuationPoint& a : tf.attenuation_points()) {
    attenuation.push_back(Json::array({a.x, a.tau}));
  }
  for (const Isosurface& i : tf.isosurfaces()) {
    isos.push_back({{"value", i.value}, {"opacity", i.opacity}, {"color", vec3(i.rgb)}});
  }
  Json j = {{"domain", Json::array({lo, hi})}, {"colors", colors}, {"attenuation", attenuation}};
  if (!isos.empty()) j["isosurfaces"] = isos;
  return j.dump();
}

std::string histogram_json(const Volume& volume, int bins) {
  std::vector<std::uint64_t> counts(std::size_t(bins), 0);
  const double lo = volume.value_min(), hi = volume.value_max();
  const double scale = hi > lo ? bins / (hi - lo) : 0.0;
  const glm::ivec3 d = volume.dims();
  for (int k = 0; k < d.z; ++k) {
    for (int j = 0; j < d.y; ++j) {
      for (int i = 0; i < d.x; ++i) {
        const int b = int((volume.voxel(i, j, k) - lo) * scale);
        ++counts[std::size_t(std::clamp(b, 0, bins - 1))];
      }
    }
  }
  return Json{{"bins", counts},
              {"min", lo},
              {"max", hi},
              {"dims", Json::array({d.x, d.y, d.z})},
              {"box_min", vec3(volume.box_min())},
              {"box_max", vec3(volume.box_max())}}
      .dump();
}

struct RenderWorker::Loaded {
  explicit Loaded(std::vector<Device> d) : devices(std::move(d)), renderer(pointers(devices)) {}
  static std::vector<Device*> pointers(std::vector<Device>& devices) {
    std::vector<Device*> p;
    for (Device& d : devices) p.push_back(&d);
    return p;
  }
  std::vector<Device> devices;
  Renderer renderer;
  // The last two volumes (two tabs on two volumes do not reload on every
  // frame), the one uploaded to the renderer, and its transfer function.
  std::vector<std::pair<std::string, std::shared_ptr<const Volume>>> volumes;
  std::string uploaded_volume, tf_state;
  std::shared_ptr<const TransferFunction> tf;
  std::string histogram;  // of the uploaded volume
  std::shared_ptr<const std::string> state_json;

  std::shared_ptr<const Volume> volume_for(const Scene& scene) {
    const std::string key = volume_key(scene);
    for (auto& [k, v] : volumes) {
      if (k == key) return v;
    }
    auto v = std::make_shared<const Volume>(load_volume(scene));
    volumes.insert(volumes.begin(), {key, v});
    if (volumes.size() > 2) volumes.pop_back();
    return v;
  }

  // Uploads the scene's volume and transfer function where they changed.
  void prepare(const Scene& scene) {
    const std::string vkey = volume_key(scene);
    const std::string state = vkey + '\x1e' + tf_key(scene);
    std::shared_ptr<const Volume> volume = volume_for(scene);
    if (state == tf_state && vkey == uploaded_volume) return;
    // Both are loaded before either is uploaded, so a bad transfer function
    // leaves the renderer as it was.
    auto new_tf = std::make_shared<const TransferFunction>(load_transfer_function(scene, *volume));
    if (vkey != uploaded_volume) {
      uploaded_volume.clear();
      renderer.set_volume(*volume);
      uploaded_volume = vkey;
      histogram = histogram_json(*volume);
    }
    renderer.set_transfer_function(*new_tf);
    tf = new_tf;
    tf_state = state;
    Json presets = Json::array();
    for (const PresetInfo& p : builtin_presets()) {
      presets.push_back({{"name", p.name}, {"description", p.description}});
    }
    Json j = {
        {"type", "state"},
        {"histogram", Json::parse(histogram)},
        {"tf", Json::parse(transfer_function_json(*tf, volume->value_min(), volume->value_max()))},
        {"presets", presets}};
    state_json = std::make_shared<const std::string>(j.dump());
  }
};

RenderWorker::RenderWorker(std::vector<Device> devices)
    : loaded_(std::make_unique<Loaded>(std::move(devices))) {
  for (const Device& d : loaded_->devices) {
    device_description_ += (device_description_.empty() ? "" : ", ") + d.description();
  }
  thread_ = std::thread([this] { loop(); });
}

RenderWorker::~RenderWorker() { stop(); }

void RenderWorker::submit(std::uint64_t requester, Job job) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return;
  const auto it = waiting_.find(requester);
  if (it != waiting_.end()) {
    it->second = std::move(job);  // superseded: the older one is dropped
  } else {
    waiting_.emplace(requester, std::move(job));
    order_.push_back(requester);
  }
  wake_.notify_one();
}

void RenderWorker::cancel(std::uint64_t requester) {
  std::lock_guard<std::mutex> lock(mutex_);
  waiting_.erase(requester);  // its place in order_ is skipped
}

void RenderWorker::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    waiting_.clear();
    order_.clear();
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void RenderWorker::loop() {
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      for (;;) {
        wake_.wait(lock, [this] { return stopping_ || !order_.empty(); });
        if (stopping_) return;
        const std::uint64_t requester = order_.front();
        order_.pop_front();
        const auto it = waiting_.find(requester);
        if (it == waiting_.end()) continue;  // cancelled
        job = std::move(it->second);
        waiting_.erase(it);
        break;
      }
    }
    JobResult result = run(job);
    if (job.done) {
      try {
        job.done(std::move(result));
      } catch (...) {
        // A requester's failure to take its result is its own.
      }
    }
  }
}

JobResult RenderWorker::run(const Job& job) {
  JobResult r;
  Loaded& L = *loaded_;
  try {
    const Scene& scene = job.scene;
    const auto t0 = std::chrono::steady_clock::now();
    L.prepare(scene);
    r.state_key = L.tf_state;
    r.state_json = L.state_json;
    if (job.kind == JobKind::Load) return r;
    if (job.kind == JobKind::Histogram) {
      r.body = L.histogram;
      return r;
    }
    Image image;
    if (scene.output.slice) {
      image = render_slice(*L.volume_for(scene), *L.tf, slice_settings(scene));
    } else {
      image = L.renderer.render(scene.camera, scene.settings, scene.tuning);
      r.kernel_ms = L.renderer.last_stats().kernel_ms;
      r.samples = L.renderer.last_stats().samples;
    }
    r.width = image.width;
    r.height = image.height;
    if (job.kind == JobKind::Png) {
      const std::string meta = metadata_text(scene);
      // zlib level 1: a fraction of the default's time for a few per cent
      // more bytes, which a local connection does not notice.
      const std::vector<std::uint8_t> png =
          encode_png(image, scene.background, ImageMetadata{meta, meta}, 1);
      r.body.assign(png.begin(), png.end());
    } else {
      r.rgba = srgb8_pixels(image, scene.background);
    }
    r.wall_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  } catch (const InputError& e) {
    r.status = 400;
    r.error = one_line(e.what());
  } catch (const std::bad_alloc&) {
    r.status = 500;
    r.error = "out of memory";
  } catch (const std::exception& e) {
    r.status = 500;
    r.error = one_line(e.what());
  }
  return r;
}

}  // namespace clrender::serve
