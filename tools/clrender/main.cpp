// clrender: render a volume with the scale-invariant or the standard volume
// rendering integral. `clrender --help` lists the flags.
//
// A thin shell over the library's Scene (clrender/scene.hpp): every flag is
// a key of the scene format, its default a default Scene's; --scene FILE is
// read by the library, the flags given here override its keys, and the
// result is rendered and written. `clrender serve` takes the same flags and
// serves the scene to the browser viewer (tools/serve, docs/viewer.md).
#include <pthread.h>
#include <sys/resource.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <chrono>
#include <clrender/cluster.hpp>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <clrender/log.hpp>
#include <clrender/renderer.hpp>
#include <clrender/scene.hpp>
#include <clrender/session.hpp>
#include <clrender/slice.hpp>
#include <clrender/sort_last.hpp>
#include <filesystem>
#include <memory>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server.hpp"
#include "turntable.hpp"
#ifdef CLRENDER_MPI
#include <clrender/mpi.hpp>
#endif

using namespace clrender;

namespace {

// What the command line holds besides the scene's keys.
struct Command {
  std::string scene, save_scene;
  bool list_devices = false, list_presets = false, quiet = false;
  bool output_given = false;  // an image is written even with --frames
  std::shared_ptr<Cluster> cluster;  // started by mpirun: render over the ranks
};

// One CLI11 option per key of the scene format, its value kept as text for
// apply_scene_values.
class SceneFlags {
 public:
  explicit SceneFlags(CLI::App& app) {
    const Scene defaults;
    for (const SceneKey& k : scene_keys()) {
      const std::string flag = k.name == "output" ? "-o,--output" : "--" + k.name;
      CLI::Option* option = nullptr;
      switch (k.kind) {
        case SceneKey::Kind::Value:
          option = app.add_option(flag, values_[k.name], k.help);
          break;
        case SceneKey::Kind::List:
          option = app.add_option(flag, lists_[k.name], k.help);
          break;
        case SceneKey::Kind::Vector3:
          option = app.add_option(flag, lists_[k.name], k.help)->delimiter(',')->expected(3);
          break;
        case SceneKey::Kind::Switch:
          option = app.add_flag(flag, switches_[k.name], k.help);
          break;
      }
      if (!k.value_type.empty()) option->type_name(k.value_type);
      const std::string shown = scene_value_text(defaults, k.name);
      if (k.kind == SceneKey::Kind::Value && !shown.empty()) option->default_str(shown);
      options_.push_back({k, option});
    }
  }

  /// The keys given on the command line, as apply_scene_values reads them.
  SceneValues given() {
    SceneValues values;
    for (const auto& [key, option] : options_) {
      if (option->count() == 0) continue;
      switch (key.kind) {
        case SceneKey::Kind::Value:
          values.push_back({key.name, {values_[key.name]}});
          break;
        case SceneKey::Kind::List:
        case SceneKey::Kind::Vector3:
          values.push_back({key.name, lists_[key.name]});
          break;
        case SceneKey::Kind::Switch:
          values.push_back({key.name, {switches_[key.name] ? "true" : "false"}});
          break;
      }
    }
    return values;
  }

  bool given(const std::string& name) const {
    for (const auto& [key, option] : options_) {
      if (key.name == name) return option->count() > 0;
    }
    return false;
  }

 private:
  std::map<std::string, std::string> values_;  // std::map: references stay valid
  std::map<std::string, std::vector<std::string>> lists_;
  std::map<std::string, bool> switches_;
  std::vector<std::pair<SceneKey, CLI::Option*>> options_;
};

// The scene as image metadata, in ImageDescription and clrender:scene, which
// `clrender --scene IMAGE` renders again.
ImageMetadata metadata_for(const Scene& scene) {
  const std::string text = scene_metadata_json(scene);
  return {text, text};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void list_devices_and_presets(const Command& c) {
  if (c.list_devices) {
    const auto devices = list_devices();
    if (devices.empty()) std::cout << "no OpenCL platform found\n";
    for (const DeviceInfo& d : devices) {
      std::cout << d.platform_index << "." << d.device_index << "  " << d.platform_name << " / "
                << d.device_name << "  (" << to_string(d.type) << ", " << d.version << ", "
                << d.compute_units << " compute units, " << (d.global_mem_bytes >> 20) << " MiB)\n";
    }
  }
  if (c.list_presets) {
    for (const PresetInfo& p : builtin_presets())
      std::cout << p.name << "  " << p.description << "\n";
  }
}

void print_timing(const Scene& scene, SceneSession& session, Image& image) {
  const RenderSettings& settings = scene.settings;
  std::vector<double> kernel_ms, wall_ms;
  for (int f = 0; f < scene.output.frames; ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    image = *session.render(scene);
    const auto t1 = std::chrono::steady_clock::now();
    kernel_ms.push_back(session.last_stats().kernel_ms);
    wall_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  const double med = median(kernel_ms);
  const auto samples = session.last_stats().samples;
  nlohmann::json j = {{"frames", scene.output.frames},
                      {"render_ms_median", med},
                      {"render_ms_min", *std::min_element(kernel_ms.begin(), kernel_ms.end())},
                      {"wall_ms_median", median(wall_ms)},
                      {"samples", samples},
                      {"msamples_per_s", double(samples) / (med * 1e3)},
                      {"device", session.device_description()},
                      {"width", settings.width},
                      {"height", settings.height},
                      {"integral", to_string(settings.integral)},
                      {"classification", to_string(settings.classification)},
                      {"voxel_layout", to_string(session.last_stats().voxel_layout)},
                      {"volume", scene.volume.spec}};
  std::cout << j.dump() << std::endl;
}

// Resident memory at its peak, in MiB.
double peak_resident_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

// `mpirun -np N clrender`: one image over the N ranks (docs/scaling.md),
// each holding one brick; rank 0 writes it. --frames N: N timed frames and
// one JSON line from rank 0.
void render_over_ranks(const Scene& scene, Cluster& cluster, std::shared_ptr<Cluster> shared,
                       bool write_output) {
  const SceneOutput& out = scene.output;
  if (out.slice || out.turntable > 0) {
    throw InputError(std::string(out.slice ? "--slice" : "--turntable") +
                     ": not with mpirun (one image, rendered over the ranks)");
  }
  SceneSessionOptions options;
  options.cluster = std::move(shared);
  SceneSession session(open_scene_devices, options);
  cluster.barrier();
  std::optional<Image> image = session.render(scene);  // also builds the programs
  if (out.frames > 0) {
    std::vector<double> wall, march_max, wait_max;
    std::uint64_t bytes = 0;
    for (int f = 0; f < out.frames; ++f) {
      cluster.barrier();
      const auto t0 = std::chrono::steady_clock::now();
      image = session.render(scene);
      const SortLastTiming& t = session.last_timing();
      std::vector<double> maxima = {t.march_ms, t.wait_ms};
      cluster.all_reduce(maxima, Reduction::Max);
      std::vector<double> sent = {double(t.bytes_sent)};
      cluster.all_reduce(sent, Reduction::Sum);
      wall.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      march_max.push_back(maxima[0]);
      wait_max.push_back(maxima[1]);
      bytes = std::uint64_t(sent[0]);
    }
    // Every rank's peak memory, against its share of the volume.
    const std::vector<double> peaks = cluster.gather(peak_resident_mb());
    if (cluster.rank() == 0) {
      const Volume& v = session.volume();
      const glm::ivec3 grid = session.last_stats().bricks, d = v.dims();
      const double wall_med = median(wall);
      const int pieces = ((scene.settings.width + kPieceColumns - 1) / kPieceColumns) *
                         ((scene.settings.height + kPieceRows - 1) / kPieceRows);
      nlohmann::json j = {
          {"ranks", cluster.size()},
          {"bricks", {grid.x, grid.y, grid.z}},
          {"frames", out.frames},
          {"wall_ms_median", wall_med},
          {"march_ms_max_median", median(march_max)},
          {"wait_ms_max_median", median(wait_max)},
          {"samples", session.last_stats().samples},
          {"msamples_per_s", double(session.last_stats().samples) / (wall_med * 1e3)},
          {"bytes_sent_per_frame", bytes},
          {"pieces", pieces},
          {"width", scene.settings.width},
          {"height", scene.settings.height},
          {"volume_bytes", double(d.x) * d.y * d.z * double(voxel_size(v.type()))},
          {"peak_resident_mb", peaks},
          {"box_reads", session.box_reads()},
          {"volume", scene.volume.spec}};
      std::cout << j.dump() << std::endl;
    }
  }
  // A failed write fails every rank.
  cluster.agree([&] {
    if (image && write_output) write_image(out.path, *image, scene.background, metadata_for(scene));
  });
}

void render(const Scene& scene, const Command& c) {
  const SceneOutput& out = scene.output;
  if (out.turntable > 0 && (out.frames > 0 || out.slice)) {
    throw InputError("--turntable: cannot be combined with --frames or --slice");
  }
  // Timing runs write an image only when asked to.
  const bool write_output = out.frames == 0 || c.output_given;
  if (write_output && out.turntable == 0) check_image_path(out.path);
  if (c.cluster) {
    render_over_ranks(scene, *c.cluster, c.cluster, write_output);
    return;
  }
  SceneSession session;
  if (out.turntable > 0) {
    cli::render_turntable(session, scene, c.quiet);
    return;
  }
  Image image = *session.render(scene);  // also warms the program cache
  if (out.slice) {
    // A slice view with isolines, drawn on the CPU; no device needed.
    write_image(out.path, image, std::nullopt, metadata_for(scene));
    return;
  }
  if (out.frames > 0) print_timing(scene, session, image);
  if (write_output) write_image(out.path, image, scene.background, metadata_for(scene));
}

// --save-scene: checked before rendering, like the image path, so a render
// whose scene cannot be saved is not started.
bool save_folder_writable(const std::string& save_scene) {
  const std::filesystem::path dir = std::filesystem::path(save_scene).parent_path();
  const std::string folder = dir.empty() ? "." : dir.string();
  std::error_code ec;
  if (std::filesystem::is_directory(folder, ec) && ::access(folder.c_str(), W_OK) == 0) {
    return true;
  }
  std::cerr << "clrender: --save-scene: cannot write " << save_scene << " (folder " << folder
            << " does not exist or is not writable)" << std::endl;
  return false;
}

// `clrender serve [render flags | --scene FILE] [--port N] [--host ADDR]
// [--data-dir DIR]`: prints one line with the page's address and serves
// until SIGINT or SIGTERM. Under mpirun rank 0 serves and renders every
// frame over all the ranks, which follow its session.
int serve_main(int argc, char** argv, const std::shared_ptr<Cluster>& cluster) {
  CLI::App app{"clrender serve: the interactive viewer in a browser (docs/viewer.md)",
               "clrender serve"};
  std::string scene_file;
  serve::ServeOptions options;
  SceneFlags flags(app);
  app.add_option("--scene", scene_file, "start from this JSON scene file (flags override it)");
  app.add_option("--port", options.port, "TCP port; 0 picks a free one")->capture_default_str();
  app.add_option("--host", options.host, "address to listen on")->capture_default_str();
  app.add_option("--data-dir", options.data_dir,
                 "folder whose files (volumes, transfer functions) scenes may name");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "clrender serve: " << e.what() << " (see --help)" << std::endl;
    return 2;
  }
  try {
    if (!scene_file.empty()) options.scene = read_scene(scene_file);
    apply_scene_values(options.scene, flags.given(), "", "--");
    options.scene.validate();
  } catch (const std::exception& e) {
    std::cerr << "clrender serve: " << e.what() << std::endl;
    return 2;
  }
  // Every thread the server starts inherits the blocked signals; this one
  // waits for them. (Followers block them too: they end when rank 0 does.)
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  options.cluster = cluster;
  if (cluster && cluster->rank() > 0) {
    try {
      serve::follow_server(options);
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "clrender serve: " << e.what() << std::endl;
      return 1;
    }
  }
  std::unique_ptr<serve::Server> server;
  try {
    server = std::make_unique<serve::Server>(std::move(options));
  } catch (const std::exception& e) {
    std::cerr << "clrender serve: " << e.what() << std::endl;
    // The other ranks follow a session that will never lead them.
    if (cluster) cluster->abort(std::string("serve: ") + e.what());
    return 1;
  }
  std::cout << "clrender: serving " << server->url() << std::endl;
  std::thread network([&] { server->run(); });
  int received = 0;
  sigwait(&signals, &received);
  server->stop();
  network.join();
  server.reset();
  return 0;
}

// Under mpirun with several ranks, MPI for the whole run (MPI_Finalize at
// the end) and the ranks as the Cluster the sessions render over; ranks
// other than 0 keep their standard error to themselves (errors every rank
// meets alike, flags and files, are rank 0's to print). Otherwise nothing.
struct Ranks {
  std::shared_ptr<Cluster> cluster;
  std::ostringstream quiet;
  std::streambuf* cerr = nullptr;

  Ranks(int* argc, char*** argv) {
#ifdef CLRENDER_MPI
    if (!launched_by_mpirun()) return;
    cluster = std::make_shared<MpiCluster>(argc, argv, [](const std::string& line) {
      std::fprintf(stderr, "clrender: %s\n", line.c_str());
      std::fflush(stderr);
    });
    if (cluster->rank() > 0) cerr = std::cerr.rdbuf(quiet.rdbuf());
#else
    (void)argc;
    (void)argv;
#endif
  }
  ~Ranks() {
    if (cerr) std::cerr.rdbuf(cerr);
  }
};

}  // namespace

int main(int argc, char** argv) {
  // The library's warnings (e.g. a rotated grid) on stderr, "PATH: warning: ...".
  set_log_callback([](const LogMessage& m) { std::cerr << to_string(m) << '\n'; });
  Ranks ranks(&argc, &argv);
  if (argc >= 2 && std::string(argv[1]) == "serve") {
    return serve_main(argc - 1, argv + 1, ranks.cluster);
  }
  CLI::App app{
      "clrender: scale-invariant volume rendering (Kraus 2005) with OpenCL\n"
      "`clrender serve [flags]` opens the viewer in a browser (clrender serve --help)"};
  Command c;
  c.cluster = ranks.cluster;
  const bool rank0 = !c.cluster || c.cluster->rank() == 0;
  SceneFlags flags(app);
  app.add_option("--scene", c.scene,
                 "read a JSON scene file, or the scene an image records (flags given here "
                 "override it)");
  app.add_option("--save-scene", c.save_scene, "write this render's scene as a JSON scene file");
  app.add_flag("--list-devices", c.list_devices, "list OpenCL devices and exit");
  app.add_flag("--list-presets", c.list_presets, "list the built-in presets and exit");
  app.add_flag("--quiet", c.quiet, "no progress bar or notes");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "clrender: " << e.what() << " (see --help)" << std::endl;
    return 2;
  }
  if (c.list_devices || c.list_presets) {
    try {
      list_devices_and_presets(c);
      return 0;
    } catch (const std::exception& e) {
      std::cerr << "clrender: " << e.what() << std::endl;
      return 1;
    }
  }
  Scene scene;
  try {
    if (!c.scene.empty()) scene = read_scene(c.scene);
    apply_scene_values(scene, flags.given(), "", "--");
    scene.validate();
  } catch (const std::exception& e) {
    std::cerr << "clrender: " << e.what() << std::endl;
    return 2;
  }
  c.output_given = flags.given("output") || scene.output.path != SceneOutput{}.path;
  if (!c.save_scene.empty() && !save_folder_writable(c.save_scene)) return 1;
  try {
    render(scene, c);
    // Every key, defaults included, so the file alone reproduces the render;
    // written after it, so a failed render leaves no scene either.
    if (!c.save_scene.empty() && rank0) {
      try {
        write_scene(c.save_scene, scene);
      } catch (const InputError& e) {
        throw InputError(std::string("--save-scene: ") + e.what());
      }
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "clrender: " << e.what() << std::endl;
    return 1;
  }
}
