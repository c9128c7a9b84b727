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

#include "scene_flags.hpp"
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

// Resident memory at its peak, in MiB.
double peak_resident_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

// --frames N: N timed frames, one JSON line (from rank 0 under mpirun, with
// each rank's share: the slowest rank's march and wait, the rays sent,
// every rank's peak memory).
void print_timing(const Scene& scene, SceneSession& session, Cluster* cluster,
                  std::optional<Image>& image) {
  const RenderSettings& settings = scene.settings;
  const std::vector<FrameTiming> timed = session.time_frames(scene, scene.output.frames, &image);
  const auto median_of = [&](double FrameTiming::*field) {
    std::vector<double> v;
    for (const FrameTiming& t : timed) v.push_back(t.*field);
    return median(v);
  };
  const std::vector<double> peaks = cluster ? cluster->gather(peak_resident_mb())
                                            : std::vector<double>{};
  if (!image) return;  // ranks other than 0
  const double kernel_med = median_of(&FrameTiming::kernel_ms);
  const double wall_med = median_of(&FrameTiming::wall_ms);
  double kernel_min = timed.front().kernel_ms;
  for (const FrameTiming& t : timed) kernel_min = std::min(kernel_min, t.kernel_ms);
  const std::uint64_t samples = timed.back().samples;
  nlohmann::json j = {{"frames", scene.output.frames},
                      {"render_ms_median", kernel_med},
                      {"render_ms_min", kernel_min},
                      {"wall_ms_median", wall_med},
                      {"samples", samples},
                      // Over ranks the frame is the pipeline's wall time.
                      {"msamples_per_s", double(samples) / ((cluster ? wall_med : kernel_med) * 1e3)},
                      {"device", session.device_description()},
                      {"width", settings.width},
                      {"height", settings.height},
                      {"integral", to_string(settings.integral)},
                      {"classification", to_string(settings.classification)},
                      {"voxel_layout", to_string(session.last_stats().voxel_layout)},
                      {"volume", scene.volume.spec}};
  if (cluster) {
    const Volume& v = session.volume();
    const glm::ivec3 grid = session.last_stats().bricks, d = v.dims();
    j.update({{"ranks", cluster->size()},
              {"bricks", {grid.x, grid.y, grid.z}},
              {"march_ms_max_median", median_of(&FrameTiming::march_ms_max)},
              {"wait_ms_max_median", median_of(&FrameTiming::wait_ms_max)},
              {"bytes_sent_per_frame", timed.back().bytes_sent},
              {"pieces", ((settings.width + kPieceColumns - 1) / kPieceColumns) *
                             ((settings.height + kPieceRows - 1) / kPieceRows)},
              {"volume_bytes", double(d.x) * d.y * d.z * double(voxel_size(v.type()))},
              {"peak_resident_mb", peaks},
              {"box_reads", session.box_reads()}});
  }
  std::cout << j.dump() << std::endl;
}

// One image, a slice view or a turntable; under mpirun one image over the
// ranks (docs/scaling.md), each holding one brick, which rank 0 writes.
void render(const Scene& scene, const Command& c) {
  const SceneOutput& out = scene.output;
  if (out.turntable > 0 && (out.frames > 0 || out.slice)) {
    throw InputError("--turntable: cannot be combined with --frames or --slice");
  }
  if (c.cluster && (out.slice || out.turntable > 0)) {
    throw InputError(std::string(out.slice ? "--slice" : "--turntable") +
                     ": not with mpirun (one image, rendered over the ranks)");
  }
  // Timing runs write an image only when asked to.
  const bool write_output = out.frames == 0 || c.output_given;
  if (write_output && out.turntable == 0) check_image_path(out.path);
  SceneSessionOptions options;
  options.cluster = c.cluster;
  SceneSession session(open_scene_devices, options);
  if (out.turntable > 0) {
    cli::render_turntable(session, scene, c.quiet);
    return;
  }
  if (c.cluster) c.cluster->barrier();
  std::optional<Image> image = session.render(scene);  // also warms the program cache
  if (out.slice) {
    // A slice view with isolines, drawn on the CPU; no device needed.
    write_image(out.path, *image, std::nullopt, metadata_for(scene));
    return;
  }
  if (out.frames > 0) print_timing(scene, session, c.cluster.get(), image);
  const auto write = [&] {
    if (image && write_output) write_image(out.path, *image, scene.background, metadata_for(scene));
  };
  if (c.cluster) {
    c.cluster->agree(write);  // a failed write fails every rank
  } else {
    write();
  }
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
  cli::SceneFlags flags(app);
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
  cli::SceneFlags flags(app);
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
