#pragma once
// The viewer's one render thread: it owns the scene session (the devices, the
// Renderer, which is not thread-safe, and every volume and transfer-function
// load: include/clrender/session.hpp), and takes
// jobs latest-wins per requester: a requester (a WebSocket, an HTTP
// connection) has at most one job waiting, and a newer one replaces it, so a
// drag never queues stale frames. Requesters are served in turn.
#include <clrender/device.hpp>
#include <clrender/cluster.hpp>
#include <clrender/scene.hpp>
#include <clrender/session.hpp>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace clrender::serve {

/// What a job asks for.
enum class JobKind {
  Load,       ///< load the scene's volume and transfer function (errors only)
  Png,        ///< a PNG file of the scene (body)
  Frame,      ///< 8-bit sRGB RGBA pixels (rgba) for the stream
  Histogram,  ///< the volume's histogram as JSON (body)
};

struct JobResult {
  int status = 200;   ///< 200, or 400 (bad input) / 500 (device) with `error`
  std::string error;  ///< one line
  std::string body;
  std::vector<std::uint8_t> rgba;
  int width = 0, height = 0;
  double kernel_ms = 0.0, wall_ms = 0.0;
  std::uint64_t samples = 0;
  /// The volume and transfer function rendered, as a key and as the
  /// stream's "state" message (histogram, the transfer function as inline
  /// JSON, presets).
  std::string state_key;
  std::shared_ptr<const std::string> state_json;
};

struct Job {
  JobKind kind = JobKind::Frame;
  Scene scene;
  std::function<void(JobResult)> done;  ///< called on the render thread
};

class RenderWorker {
 public:
  /// Takes the devices (open_devices; several render sort-last) and
  /// starts the thread. `cluster`: render every frame over its ranks, rank 0
  /// (this one) leading the others' sessions (follow_server).
  explicit RenderWorker(std::vector<Device> devices, std::shared_ptr<Cluster> cluster = nullptr);
  /// The session a render thread uses on these devices (and the one a
  /// follower rank mirrors it with).
  static SceneSession make_session(std::vector<Device> devices, std::shared_ptr<Cluster> cluster);
  ~RenderWorker();
  RenderWorker(const RenderWorker&) = delete;
  RenderWorker& operator=(const RenderWorker&) = delete;

  /// Queues `job` for `requester`, replacing (and dropping) its waiting one.
  void submit(std::uint64_t requester, Job job);
  /// Drops `requester`'s waiting job, if any.
  void cancel(std::uint64_t requester);
  /// Finishes the job in progress, drops the rest and joins the thread.
  void stop();

  std::string device_description() const { return device_description_; }

 private:
  struct Loaded;
  void loop();
  JobResult run(const Job& job);

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::uint64_t> order_;
  std::map<std::uint64_t, Job> waiting_;
  bool stopping_ = false;
  std::string device_description_;
  std::unique_ptr<Loaded> loaded_;  // touched only by the thread
  std::thread thread_;
};

/// The histogram of the session's volume: `bins` counts over [min, max]
/// (SceneSession::histogram; over ranks, of the whole volume).
std::string histogram_json(SceneSession& session, int bins = 256);

}  // namespace clrender::serve
