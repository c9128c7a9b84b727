// clrender_viewer_bench: the viewer's speed end to end, through its sockets
// as the page uses them (issue 16's targets; docs/viewer.md, "Speed"). Not a
// test: it prints medians and ratios as JSON.
//
//   clrender_viewer_bench [--volume builtin:marschner-lobb:128] [--frames 30]
//
// drag:      stream frames at the drag resolution (half the full size a
//            side), one waited for before the next, camera turning
// full:      the same at the full size (512x512)
// tf_edit:   a transfer-function point moved, to the new full frame
// api_render: GET /api/render of the full size (PNG), against the CLI's
//            `--frames` render of the same scene (its wall_ms_median)
#include <algorithm>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "server.hpp"

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Json = nlohmann::json;
using clock_type = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double ms_since(clock_type::time_point t0) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

struct Stream {
  asio::io_context ioc;
  websocket::stream<tcp::socket> ws{ioc};
  Stream(int port, const std::string& token) {
    ws.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws.next_layer().set_option(tcp::no_delay(true));  // as a browser does
    ws.handshake("127.0.0.1:" + std::to_string(port), "/api/stream?token=" + token);
  }
  // Sends a scene and waits for its frame; returns the server's kernel ms.
  double frame(std::uint64_t id, const Json& scene) {
    ws.text(true);
    ws.write(asio::buffer(Json{{"id", id}, {"scene", scene}}.dump()));
    for (;;) {
      beast::flat_buffer b;
      ws.read(b);
      const std::string m = beast::buffers_to_string(b.data());
      if (!ws.got_binary()) {
        if (m.find("\"error\"") != std::string::npos) throw std::runtime_error(m);
        continue;
      }
      double kernel_ms;
      std::memcpy(&kernel_ms, m.data() + 16, 8);
      return kernel_ms;
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string volume = "builtin:marschner-lobb:128", cli = CLRENDER_CLI_PATH;
  int frames = 30;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--volume") volume = argv[i + 1];
    if (a == "--frames") frames = std::max(3, std::atoi(argv[i + 1]));
  }
  clrender::serve::ServeOptions o;
  o.scene.volume.spec = volume;
  o.scene.settings.width = o.scene.settings.height = 512;
  o.port = 0;
  clrender::serve::Server server(std::move(o));
  std::thread network([&] { server.run(); });
  const int port = server.port();

  const auto get = [&](const std::string& target, std::string* body) {
    asio::io_context ioc;
    tcp::socket socket(ioc);
    socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    socket.set_option(tcp::no_delay(true));
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
    req.set(http::field::authorization, "Bearer " + server.token());
    http::write(socket, req);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(256 << 20);
    http::read(socket, buffer, parser);
    if (parser.get().result_int() != 200) throw std::runtime_error(parser.get().body());
    if (body) *body = parser.get().body();
  };
  std::string text;
  get("/api/scene", &text);
  Json scene = Json::parse(text);
  Json result = {{"volume", volume}, {"frames", frames}};
  try {
    Stream stream(port, server.token());
    std::uint64_t id = 1;
    stream.frame(id++, scene);  // compiles the kernels, builds the table
    const auto series = [&](const std::string& size, bool tf_edit) {
      std::vector<double> wall, kernel;
      Json s = scene;
      s["size"] = size;
      stream.frame(id++, s);  // warm at this size
      for (int f = 0; f < frames; ++f) {
        if (tf_edit) {
          // The inline transfer function with its attenuation's top moved.
          s["tf"] = {{"colors", {{0, 0.2, 0.3, 0.8}, {1, 0.9, 0.4, 0.2}}},
                     {"attenuation", {{0, 0}, {0.3, 0}, {1, 6.0 + 0.05 * f}}}};
        } else {
          s["azimuth"] = 3.0 * f;
        }
        const auto t0 = clock_type::now();
        kernel.push_back(stream.frame(id++, s));
        wall.push_back(ms_since(t0));
      }
      return Json{{"size", size},
                  {"wall_ms_median", median(wall)},
                  {"kernel_ms_median", median(kernel)},
                  {"fps", 1000.0 / median(wall)}};
    };
    result["drag"] = series("256x256", false);
    result["full"] = series("512x512", false);
    result["tf_edit"] = series("512x512", true);

    std::vector<double> api;
    get("/api/render?width=512&height=512", nullptr);  // warm
    for (int f = 0; f < frames; ++f) {
      const auto t0 = clock_type::now();
      get("/api/render?width=512&height=512", nullptr);
      api.push_back(ms_since(t0));
    }
    // The CLI on the same scene, in a child process on the same device.
    const std::string file =
        (std::filesystem::temp_directory_path() / "clrender_viewer_bench.json").string();
    scene["size"] = "512x512";
    std::FILE* f = std::fopen(file.c_str(), "w");
    std::fputs(scene.dump().c_str(), f);
    std::fclose(f);
    const std::string command =
        cli + " --scene " + file + " --frames " + std::to_string(frames) + " --quiet";
    std::FILE* p = popen(command.c_str(), "r");
    std::string out;
    char buf[4096];
    while (p && std::fgets(buf, sizeof buf, p)) out += buf;
    if (p) pclose(p);
    std::filesystem::remove(file);
    const Json timing = Json::parse(out);
    result["api_render"] = {
        {"wall_ms_median", median(api)},
        {"cli_wall_ms_median", timing.at("wall_ms_median")},
        {"cli_render_ms_median", timing.at("render_ms_median")},
        {"ratio_to_cli_wall", median(api) / timing.at("wall_ms_median").get<double>()}};
    result["device"] = timing.at("device");
  } catch (const std::exception& e) {
    result["error"] = e.what();
  }
  server.stop();
  network.join();
  std::cout << result.dump(2) << std::endl;
  return result.contains("error") ? 1 : 0;
}
