// The viewer's render thread (render_worker.hpp).
#include "render_worker.hpp"

#include <chrono>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/session.hpp>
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

Json vec3(const glm::dvec3& v) { return Json::array({v.x, v.y, v.z}); }

}  // namespace

std::string histogram_json(SceneSession& session, int bins) {
  const std::vector<std::uint64_t> counts = session.histogram(bins);
  const Volume& volume = session.volume();
  const double lo = volume.value_min(), hi = volume.value_max();
  const glm::ivec3 d = volume.dims();
  return Json{{"bins", counts},
              {"min", lo},
              {"max", hi},
              {"dims", Json::array({d.x, d.y, d.z})},
              {"box_min", vec3(volume.box_min())},
              {"box_max", vec3(volume.box_max())}}
      .dump();
}

struct RenderWorker::Loaded {
  explicit Loaded(SceneSession s) : session(std::move(s)) {}
  SceneSession session;
  // What the stream's "state" message is made of, by the session's
  // versions of the volume and transfer function they were made from.
  std::uint64_t histogram_version = 0;
  std::string histogram;
  std::string state_key;
  std::shared_ptr<const std::string> state_json;

  // Loads the scene's volume and transfer function where they changed.
  void commit(const Scene& scene) {
    session.commit(scene);
    const std::string key = std::to_string(session.volume_version()) + ':' +
                            std::to_string(session.transfer_function_version());
    if (key == state_key) return;
    const Volume& volume = session.volume();
    if (histogram_version != session.volume_version()) {
      histogram = histogram_json(session);
      histogram_version = session.volume_version();
    }
    Json presets = Json::array();
    for (const PresetInfo& p : builtin_presets()) {
      presets.push_back({{"name", p.name}, {"description", p.description}});
    }
    const auto range = std::make_pair(volume.value_min(), volume.value_max());
    Json j = {{"type", "state"},
              {"histogram", Json::parse(histogram)},
              {"tf", Json::parse(to_json(session.transfer_function(), range))},
              {"presets", presets}};
    state_json = std::make_shared<const std::string>(j.dump());
    state_key = key;
  }
};

SceneSession RenderWorker::make_session(std::vector<Device> devices,
                                        std::shared_ptr<Cluster> cluster) {
  std::vector<std::shared_ptr<Device>> shared;
  for (Device& d : devices) shared.push_back(std::make_shared<Device>(std::move(d)));
  SceneSessionOptions o;
  o.kept_volumes = 2;  // two tabs on two volumes do not reload on every frame
  o.cluster = std::move(cluster);
  o.lead = true;
  return SceneSession(std::move(shared), o);
}

RenderWorker::RenderWorker(std::vector<Device> devices, std::shared_ptr<Cluster> cluster) {
  for (const Device& d : devices) {
    device_description_ += (device_description_.empty() ? "" : ", ") + d.description();
  }
  loaded_ = std::make_unique<Loaded>(make_session(std::move(devices), std::move(cluster)));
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
    L.commit(scene);
    r.state_key = L.state_key;
    r.state_json = L.state_json;
    if (job.kind == JobKind::Load) return r;
    if (job.kind == JobKind::Histogram) {
      r.body = L.histogram;
      return r;
    }
    // Over ranks the image is rank 0's: this one's.
    const Image image = *L.session.render(scene);
    if (!scene.output.slice) {
      r.kernel_ms = L.session.last_stats().kernel_ms;
      r.samples = L.session.last_stats().samples;
    }
    r.width = image.width;
    r.height = image.height;
    if (job.kind == JobKind::Png) {
      const std::string meta = L.session.metadata_json(scene);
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
