// The viewer's server over real sockets (tools/serve/server.hpp), in this
// process on a free port: status codes, the scene round trip, the PNG, the
// histogram, the WebSocket stream, bad input that must not stop it; and
// `clrender serve` as a child process (its one line, its exit on SIGTERM).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <clrender/io.hpp>
#include <clrender/renderer.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "device_fixture.hpp"
#include "render_worker.hpp"
#include "server.hpp"

namespace clrender::serve {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Json = nlohmann::json;

Scene small_scene() {
  Scene s;
  s.volume.spec = "builtin:marschner-lobb:32";
  s.settings.width = 64;
  s.settings.height = 48;
  s.camera.azimuth_deg = 25;
  return s;
}

// One server for the whole suite (the kernels compile once).
class ServeServer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ServeOptions o;
    o.scene = small_scene();
    o.port = 0;
    server_ = new Server(std::move(o));
    thread_ = new std::thread([] { server_->run(); });
  }
  static void TearDownTestSuite() {
    server_->stop();
    thread_->join();
    delete thread_;
    delete server_;
  }

  static std::string host() { return "127.0.0.1:" + std::to_string(server_->port()); }

  struct Reply {
    int status = 0;
    std::string body, content_type;
  };

  // One request on a fresh connection.
  static Reply request(http::verb verb, const std::string& target, const std::string& body = "",
                       bool token = true,
                       const std::vector<std::pair<std::string, std::string>>& headers = {}) {
    asio::io_context ioc;
    tcp::socket socket(ioc);
    socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, host());
    if (token) req.set(http::field::authorization, "Bearer " + server_->token());
    for (const auto& [k, v] : headers) req.set(k, v);
    req.body() = body;
    req.prepare_payload();
    http::write(socket, req);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(64 << 20);
    http::read(socket, buffer, parser);
    const auto& res = parser.get();
    return {int(res.result_int()), res.body(), std::string(res[http::field::content_type])};
  }

  static std::string put_scene(const Scene& s) {
    const Reply r = request(http::verb::put, "/api/scene", scene_to_json(s));
    EXPECT_EQ(r.status, 200) << r.body;
    return r.body;
  }

  static Server* server_;
  static std::thread* thread_;
};
Server* ServeServer::server_ = nullptr;
std::thread* ServeServer::thread_ = nullptr;

// The straight-alpha pixels of a PNG in memory.
std::vector<std::uint8_t> decode_png(const std::string& bytes, int& w, int& h) {
  const std::string path = ::testing::TempDir() + "clrender_serve_render.png";
  {
    std::ofstream f(path, std::ios::binary);
    f << bytes;
  }
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // as stored, not premultiplied
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) return {};
  w = in->spec().width;
  h = in->spec().height;
  std::vector<std::uint8_t> px(std::size_t(w) * h * in->spec().nchannels);
  in->read_image(0, 0, 0, -1, OIIO::TypeDesc::UINT8, px.data());
  return px;
}

// The same scene through the library, as the CLI renders it.
std::vector<std::uint8_t> library_pixels(const Scene& s) {
  const Volume v = load_volume(s);
  Renderer r(test::shared_device());
  r.set_volume(v);
  r.set_transfer_function(load_transfer_function(s, v));
  return srgb8_pixels(r.render(s.camera, s.settings, s.tuning), s.background);
}

TEST_F(ServeServer, PageIsServedAndOtherPathsAreNotFound) {
  const Reply page = request(http::verb::get, "/", "", false);
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("viewer.js"), std::string::npos);
  EXPECT_EQ(request(http::verb::get, "/viewer.js", "", false).status, 200);
  EXPECT_EQ(request(http::verb::get, "/../../etc/passwd", "", false).status, 404);
  EXPECT_EQ(request(http::verb::get, "/%2e%2e/%2e%2e/etc/passwd", "", false).status, 404);
  EXPECT_EQ(request(http::verb::get, "/api/nothing").status, 404);
}

TEST_F(ServeServer, TokenHostAndOriginAreChecked) {
  EXPECT_EQ(request(http::verb::get, "/api/scene", "", false).status, 401);
  EXPECT_EQ(request(http::verb::get, "/api/scene?token=" + server_->token(), "", false).status,
            200);
  EXPECT_EQ(request(http::verb::get, "/api/scene", "", true, {{"Host", "rebound.example"}}).status,
            403);
  EXPECT_EQ(
      request(http::verb::get, "/api/scene", "", true, {{"Origin", "http://evil.example"}}).status,
      403);
  EXPECT_EQ(
      request(http::verb::get, "/api/scene", "", true, {{"Origin", "http://" + host()}}).status,
      200);
  EXPECT_EQ(request(http::verb::get, "/api/scene", "", true,
                    {{"Host", "localhost:" + std::to_string(server_->port())}})
                .status,
            200);
}

TEST_F(ServeServer, SceneRoundTripsAndABadSceneKeepsThePrevious) {
  Scene s = small_scene();
  s.camera.azimuth_deg = 40;
  s.camera.elevation_deg = -10;
  put_scene(s);
  const Reply got = request(http::verb::get, "/api/scene");
  ASSERT_EQ(got.status, 200);
  EXPECT_NE(got.content_type.find("application/json"), std::string::npos);
  const Scene back = parse_scene(got.body, "GET /api/scene", "");
  EXPECT_EQ(scene_to_json(back), scene_to_json(s));

  const Reply bad = request(http::verb::put, "/api/scene", R"({"azimuth": "sideways"})");
  EXPECT_EQ(bad.status, 400);
  const Json e = Json::parse(bad.body);
  ASSERT_TRUE(e.contains("error"));
  EXPECT_EQ(e["error"].get<std::string>().find('\n'), std::string::npos);
  EXPECT_EQ(request(http::verb::put, "/api/scene", R"({"volume": "/etc/passwd"})").status, 403);
  EXPECT_EQ(request(http::verb::get, "/api/scene").body, got.body);  // unchanged
  put_scene(small_scene());
}

TEST_F(ServeServer, FileOutsideDataDirIsForbidden) {
  // No --data-dir here: any file but the starting volume is refused, before
  // anything is read.
  EXPECT_EQ(request(http::verb::put, "/api/scene", R"({"volume": "nowhere.nrrd"})").status, 403);
}

// A second server with a data folder: a scene naming a file there that
// cannot be loaded parses and is allowed, then fails to load: 400, and the
// previous scene stays.
TEST(ServeDataDir, UnloadableFileIs400AndThePreviousSceneStays) {
  const std::string dir = ::testing::TempDir() + "clrender_serve_data";
  std::filesystem::create_directories(dir);
  { std::ofstream(dir + "/broken.nrrd") << "NRRD0004\nnot a header\n"; }
  ServeOptions o;
  o.scene = small_scene();
  o.port = 0;
  o.data_dir = dir;
  Server server(std::move(o));
  std::thread t([&] { server.run(); });
  const auto call = [&](http::verb verb, const std::string& target, const std::string& body) {
    asio::io_context ioc;
    tcp::socket socket(ioc);
    socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, "localhost:" + std::to_string(server.port()));
    req.set(http::field::authorization, "Bearer " + server.token());
    req.body() = body;
    req.prepare_payload();
    http::write(socket, req);
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    http::read(socket, buffer, res);
    return std::make_pair(int(res.result_int()), res.body());
  };
  const auto before = call(http::verb::get, "/api/scene", "");
  ASSERT_EQ(before.first, 200);
  for (const char* volume : {"broken.nrrd", "missing.nrrd"}) {
    const auto put =
        call(http::verb::put, "/api/scene", std::string(R"({"volume": ")") + volume + R"("})");
    EXPECT_EQ(put.first, 400) << volume << ": " << put.second;
    EXPECT_NE(Json::parse(put.second).at("error").get<std::string>().find(volume),
              std::string::npos)
        << put.second;
  }
  EXPECT_EQ(call(http::verb::get, "/api/scene", "").second, before.second);
  server.stop();
  t.join();
  std::filesystem::remove_all(dir);
}

TEST_F(ServeServer, BodyOverOneMebibyteIs413AndTheServerGoesOn) {
  const Reply r = request(http::verb::put, "/api/scene", std::string((1 << 20) + 100, ' '));
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(request(http::verb::get, "/api/scene").status, 200);
}

TEST_F(ServeServer, RenderIsAPngOfTheSceneAsTheLibraryRendersIt) {
  put_scene(small_scene());
  const Reply r = request(http::verb::get, "/api/render?width=40&height=30");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "image/png");
  int w = 0, h = 0;
  const std::vector<std::uint8_t> px = decode_png(r.body, w, h);
  ASSERT_EQ(w, 40);
  ASSERT_EQ(h, 30);
  Scene s = small_scene();
  s.settings.width = 40;
  s.settings.height = 30;
  EXPECT_EQ(px, library_pixels(s));
  std::size_t opaque = 0;
  for (std::size_t i = 3; i < px.size(); i += 4) opaque += px[i] > 8;
  EXPECT_GT(opaque, px.size() / 4 / 10) << "the render is blank";
  EXPECT_EQ(request(http::verb::get, "/api/render?width=0").status, 400);
  EXPECT_EQ(request(http::verb::get, "/api/render?width=9000").status, 400);
}

TEST_F(ServeServer, HistogramCountsEveryVoxel) {
  const Reply r = request(http::verb::get, "/api/histogram");
  ASSERT_EQ(r.status, 200) << r.body;
  const Json j = Json::parse(r.body);
  std::uint64_t total = 0;
  for (const auto& b : j.at("bins")) total += b.get<std::uint64_t>();
  EXPECT_EQ(total, 32u * 32u * 32u);
  EXPECT_LT(j.at("min").get<double>(), j.at("max").get<double>());
}

TEST_F(ServeServer, MalformedHttpIs400AndTheServerGoesOn) {
  for (const std::string& garbage :
       {std::string("GARBAGE\r\n\r\n"), std::string("GET / HTTP/9.9\r\nHost: x\r\n\r\n"),
        std::string("GET / HTTP/1.1\r\nHost: x\r\nContent-Length: zz\r\n\r\n"),
        std::string("\x00\x01\x02\r\n\r\n", 7)}) {
    asio::io_context ioc;
    tcp::socket socket(ioc);
    socket.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    asio::write(socket, asio::buffer(garbage));
    std::string answer(4096, '\0');
    beast::error_code ec;
    const std::size_t n = socket.read_some(asio::buffer(answer), ec);
    answer.resize(n);
    EXPECT_NE(answer.find("400"), std::string::npos) << answer;
  }
  EXPECT_EQ(request(http::verb::get, "/api/scene").status, 200);
}

// A WebSocket client of /api/stream.
struct StreamClient {
  asio::io_context ioc;
  websocket::stream<tcp::socket> ws{ioc};
  explicit StreamClient(int port, const std::string& target, const std::string& origin = "") {
    ws.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws.set_option(websocket::stream_base::decorator([origin](websocket::request_type& r) {
      if (!origin.empty()) r.set(http::field::origin, origin);
    }));
    ws.handshake("127.0.0.1:" + std::to_string(port), target);
  }
  void send(const Json& j) {
    ws.text(true);
    ws.write(asio::buffer(j.dump()));
  }
  // The next message: (binary, bytes).
  std::pair<bool, std::string> receive() {
    beast::flat_buffer b;
    ws.read(b);
    return {ws.got_binary(), beast::buffers_to_string(b.data())};
  }
};

std::uint32_t u32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | std::uint8_t(s[at + k]);
  return v;
}

Json scene_json(const Scene& s) { return Json::parse(scene_to_json(s)); }

TEST_F(ServeServer, StreamSendsStateThenFramesAndErrorsForBadMessages) {
  StreamClient c(server_->port(), "/api/stream?token=" + server_->token(), "http://" + host());
  Scene s = small_scene();
  c.send({{"id", 1}, {"scene", scene_json(s)}});
  auto [binary, state] = c.receive();
  ASSERT_FALSE(binary);
  const Json st = Json::parse(state);
  EXPECT_EQ(st.at("type"), "state");
  EXPECT_TRUE(st.at("tf").contains("attenuation"));
  EXPECT_TRUE(st.at("histogram").contains("bins"));
  auto [binary2, frame] = c.receive();
  ASSERT_TRUE(binary2);
  ASSERT_EQ(frame.substr(0, 4), "CLRF");
  EXPECT_EQ(u32(frame, 4), 1u);
  ASSERT_EQ(u32(frame, 8), 64u);
  ASSERT_EQ(u32(frame, 12), 48u);
  ASSERT_EQ(frame.size(), 40u + 64 * 48 * 4);
  EXPECT_EQ(std::vector<std::uint8_t>(frame.begin() + 40, frame.end()), library_pixels(s));

  c.send({{"id", 2}, {"scene", {{"azimut", 3}}}});
  auto [b3, err] = c.receive();
  ASSERT_FALSE(b3);
  const Json e = Json::parse(err);
  EXPECT_EQ(e.at("type"), "error");
  EXPECT_EQ(e.at("id"), 2);
  EXPECT_EQ(e.at("status"), 400);
  c.ws.text(true);
  c.ws.write(asio::buffer(std::string("{not json")));
  EXPECT_EQ(Json::parse(c.receive().second).at("type"), "error");

  // Latest wins: of a burst, the last is always rendered, in order.
  for (int id = 10; id < 16; ++id) {
    s.camera.azimuth_deg = id * 7;
    c.send({{"id", id}, {"scene", scene_json(s)}});
  }
  std::uint32_t last = 0;
  int frames = 0;
  while (last != 15) {
    auto [b, m] = c.receive();
    if (!b) continue;
    const std::uint32_t id = u32(m, 4);
    EXPECT_GT(id, last);
    last = id;
    ++frames;
  }
  EXPECT_LE(frames, 6);
}

// Two tabs at once: each gets its own scene's frames.
TEST_F(ServeServer, TwoStreamsRenderTheirOwnScenes) {
  StreamClient a(server_->port(), "/api/stream?token=" + server_->token());
  StreamClient b(server_->port(), "/api/stream?token=" + server_->token());
  Scene sa = small_scene(), sb = small_scene();
  sb.camera.azimuth_deg = 120;
  sb.settings.width = 32;
  a.send({{"id", 1}, {"scene", scene_json(sa)}});
  b.send({{"id", 1}, {"scene", scene_json(sb)}});
  const auto frame_of = [](StreamClient& c) {
    for (;;) {
      auto [binary, m] = c.receive();
      if (binary) return m;
    }
  };
  const std::string fa = frame_of(a), fb = frame_of(b);
  EXPECT_EQ(std::vector<std::uint8_t>(fa.begin() + 40, fa.end()), library_pixels(sa));
  EXPECT_EQ(std::vector<std::uint8_t>(fb.begin() + 40, fb.end()), library_pixels(sb));
}

TEST_F(ServeServer, StreamNeedsTokenAndOwnOrigin) {
  EXPECT_THROW(StreamClient(server_->port(), "/api/stream"), beast::system_error);
  EXPECT_THROW(
      StreamClient(server_->port(), "/api/stream?token=" + server_->token(), "http://evil.example"),
      beast::system_error);
  EXPECT_EQ(request(http::verb::get, "/api/scene").status, 200);
}

// The render thread, deterministically: while it is busy, three jobs of one
// requester leave only the last.
TEST(ServeWorker, NewerJobSupersedesTheWaitingOne) {
  RenderWorker worker(open_devices(Scene{}));
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> busy;
  Job block;
  block.kind = JobKind::Load;
  block.scene = small_scene();
  block.done = [&busy, released](JobResult) {
    busy.set_value();
    released.wait();
  };
  worker.submit(1, std::move(block));
  busy.get_future().wait();
  std::mutex m;
  std::vector<int> ran;
  std::promise<void> finished;
  for (int k = 0; k < 3; ++k) {
    Job j;
    j.kind = JobKind::Load;
    j.scene = small_scene();
    j.done = [&, k](JobResult r) {
      EXPECT_EQ(r.status, 200) << r.error;
      std::lock_guard<std::mutex> lock(m);
      ran.push_back(k);
      if (k == 2) finished.set_value();
    };
    worker.submit(2, std::move(j));
  }
  release.set_value();
  finished.get_future().wait();
  worker.stop();
  EXPECT_EQ(ran, std::vector<int>{2});
}

TEST(ServeWorker, BadSceneIs400AndTheNextRenders) {
  RenderWorker worker(open_devices(Scene{}));
  const auto run = [&](const Scene& s) {
    std::promise<JobResult> p;
    Job j;
    j.kind = JobKind::Frame;
    j.scene = s;
    j.done = [&p](JobResult r) { p.set_value(std::move(r)); };
    worker.submit(1, std::move(j));
    return p.get_future().get();
  };
  Scene bad = small_scene();
  bad.volume.spec = "/nonexistent/v.nrrd";
  const JobResult r = run(bad);
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.error.find("v.nrrd"), std::string::npos);
  const JobResult ok = run(small_scene());
  EXPECT_EQ(ok.status, 200) << ok.error;
  EXPECT_EQ(ok.rgba.size(), 64u * 48 * 4);
}

// `clrender serve` as a person starts it.
struct Child {
  pid_t pid = -1;
  FILE* out = nullptr;
};
Child start_cli(const std::vector<std::string>& args) {
  int fd[2];
  if (pipe(fd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fd[1], 1);
    close(fd[0]);
    close(fd[1]);
    std::vector<char*> argv;
    static std::string cli = CLRENDER_CLI_PATH;
    argv.push_back(cli.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(cli.c_str(), argv.data());
    _exit(127);
  }
  close(fd[1]);
  return {pid, fdopen(fd[0], "r")};
}

TEST(ServeCli, PrintsOneLineWithAFreshTokenAndExitsZeroOnSignal) {
  std::vector<std::string> tokens;
  for (int sig : {SIGTERM, SIGINT}) {
    Child c = start_cli(
        {"serve", "--volume", "builtin:marschner-lobb:32", "--size", "32x32", "--port", "0"});
    ASSERT_GT(c.pid, 0);
    char line[512] = {0};
    ASSERT_NE(std::fgets(line, sizeof line, c.out), nullptr);
    const std::regex shape(
        R"(clrender: serving http://127\.0\.0\.1:([0-9]+)/\?token=([0-9a-f]{32,})\n)");
    std::cmatch m;
    ASSERT_TRUE(std::regex_match(line, m, shape)) << line;
    EXPECT_NE(m[1].str(), "0");
    tokens.push_back(m[2].str());
    kill(c.pid, sig);
    int status = 0;
    waitpid(c.pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
    char rest[64];
    EXPECT_EQ(std::fgets(rest, sizeof rest, c.out), nullptr) << "more than one line";
    std::fclose(c.out);
  }
  EXPECT_NE(tokens[0], tokens[1]);
}

TEST(ServeCli, MissingVolumeFailsAtStart) {
  Child c = start_cli({"serve", "--volume", "/nonexistent/v.nrrd", "--port", "0"});
  int status = 0;
  waitpid(c.pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  char line[64];
  EXPECT_EQ(std::fgets(line, sizeof line, c.out), nullptr);
  std::fclose(c.out);
}

}  // namespace
}  // namespace clrender::serve
