// The viewer's server (server.hpp): Boost.Beast over one Asio thread for the
// network, and one render thread (render_worker.hpp) for everything the
// library computes. Every handler runs on the network thread, so session
// state needs no locks; the render thread posts its results back to it.
#include "server.hpp"

#include <clrender/session.hpp>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <clrender/error.hpp>
#include <cstring>
#include <deque>
#include <filesystem>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>

#include "render_worker.hpp"
#include "routes.hpp"

namespace clrender::serve {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Json = nlohmann::json;
namespace fs = std::filesystem;

struct Server::Impl {
  ServeOptions options;
  Policy policy;
  std::unique_ptr<RenderWorker> worker;
  std::mutex scene_mutex;
  Scene scene;  // the current scene (GET/PUT /api/scene, /api/render)
  std::uint64_t next_requester = 1;
  int port = 0;
  // Last, so it goes first: its handlers (the sessions) still see the rest.
  asio::io_context ioc{1};
  tcp::acceptor acceptor{ioc};

  ~Impl() {
    // The render thread's pending results hold sessions, whose sockets
    // belong to ioc: drop them while it lives.
    if (worker) worker->stop();
  }

  Scene current_scene() {
    std::lock_guard<std::mutex> lock(scene_mutex);
    return scene;
  }
  std::string scene_json() {
    SceneWriteOptions o;  // absolute paths: the page saves it anywhere
    return scene_to_json(current_scene(), o);
  }
  void accept();
};

namespace {

// A plain HTTP connection: requests in turn (keep-alive), until it becomes
// a WebSocket or closes.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, Server::Impl& server)
      : stream_(std::move(socket)), server_(server), requester_(server.next_requester++) {}

  void start() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->body_limit(kMaxBodyBytes);
    parser_->header_limit(64 * 1024);
    stream_.expires_after(std::chrono::seconds(120));
    http::async_read(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  static bool is_parse_error(const beast::error_code& ec) {
    return &ec.category() == &http::make_error_code(http::error::bad_method).category();
  }

  void on_read(beast::error_code ec) {
    if (ec == http::error::end_of_stream) return shut_down();
    if (ec == http::error::body_limit) {
      version_ = 11;
      return send(413, "application/json", error_body("request body over 1 MiB"), true);
    }
    if (ec) {
      if (is_parse_error(ec)) {
        version_ = 11;
        return send(400, "application/json", error_body("malformed HTTP request"), true);
      }
      return;  // the peer went away or timed out
    }
    Request request = parser_->release();
    version_ = request.version();
    keep_alive_ = request.keep_alive();
    Routed r = route(request, server_.policy);
    switch (r.action) {
      case Action::Respond:
        return send(r.status, r.content_type, std::move(r.body));
      case Action::GetScene:
        return send(200, "application/json", server_.scene_json());
      case Action::PutScene: {
        Scene scene = std::move(*r.scene);
        return submit(JobKind::Load, scene, [scene](HttpSession& s, JobResult res) {
          if (res.status != 200) {
            return s.send(res.status, "application/json", error_body(res.error));
          }
          {
            std::lock_guard<std::mutex> lock(s.server_.scene_mutex);
            s.server_.scene = scene;
          }
          s.send(200, "application/json", s.server_.scene_json());
        });
      }
      case Action::Render: {
        Scene scene = server_.current_scene();
        if (r.width) scene.settings.width = r.width;
        if (r.height) scene.settings.height = r.height;
        return submit(JobKind::Png, scene, [](HttpSession& s, JobResult res) {
          if (res.status != 200) {
            return s.send(res.status, "application/json", error_body(res.error));
          }
          s.send(200, "image/png", std::move(res.body));
        });
      }
      case Action::Histogram:
        return submit(JobKind::Histogram, server_.current_scene(),
                      [](HttpSession& s, JobResult res) {
                        if (res.status != 200) {
                          return s.send(res.status, "application/json", error_body(res.error));
                        }
                        s.send(200, "application/json", std::move(res.body));
                      });
      case Action::Stream:
        return become_stream(std::move(request));
    }
  }

  template <typename Then>
  void submit(JobKind kind, Scene scene, Then then) {
    Job job;
    job.kind = kind;
    job.scene = std::move(scene);
    auto self = shared_from_this();
    job.done = [self, then](JobResult res) {
      asio::post(self->stream_.get_executor(),
                 [self, then, res = std::move(res)]() mutable { then(*self, std::move(res)); });
    };
    server_.worker->submit(requester_, std::move(job));
  }

  void become_stream(Request request);

 public:
  void send(int status, const std::string& type, std::string body, bool close = false) {
    auto res = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(status), version_);
    res->set(http::field::server, "clrender");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->set("X-Content-Type-Options", "nosniff");
    res->keep_alive(keep_alive_ && !close);
    res->body() = std::move(body);
    res->prepare_payload();
    stream_.expires_after(std::chrono::seconds(120));
    http::async_write(stream_, *res,
                      [self = shared_from_this(), res, close](beast::error_code ec, std::size_t) {
                        if (ec) return;
                        if (close) return self->drain_and_close();
                        if (res->need_eof()) return self->shut_down();
                        self->read();
                      });
  }

 private:
  void shut_down() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
  }

  // After refusing a request whose body is still arriving (413, 400): read
  // and drop what the peer sends for a while, so closing does not reset the
  // connection before it has read the answer.
  void drain_and_close() {
    shut_down();
    drain_.resize(64 * 1024);
    stream_.expires_after(std::chrono::seconds(5));
    drain_step();
  }
  void drain_step() {
    stream_.async_read_some(asio::buffer(drain_),
                            [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                              self->drained_ += n;
                              if (ec || self->drained_ > (std::size_t(64) << 20)) {
                                beast::error_code ignored;
                                self->stream_.socket().close(ignored);
                                return;
                              }
                              self->drain_step();
                            });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Server::Impl& server_;
  std::uint64_t requester_;
  unsigned version_ = 11;
  bool keep_alive_ = false;
  std::vector<char> drain_;
  std::size_t drained_ = 0;
};

// /api/stream (docs/viewer.md): scenes in as text, frames out as binary.
class StreamSession : public std::enable_shared_from_this<StreamSession> {
 public:
  StreamSession(tcp::socket socket, Server::Impl& server)
      : ws_(std::move(socket)), server_(server), requester_(server.next_requester++) {}

  void start(Request request) {
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(kMaxBodyBytes);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (!ec) self->read();
    });
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      closed_ = true;
      server_.worker->cancel(requester_);
      return;
    }
    const bool text = ws_.got_text();
    std::string message = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    std::uint64_t id = 0;
    try {
      if (!text) throw Refusal{400, "stream: messages are JSON text"};
      StreamRequest r = parse_stream_message(message, server_.policy, id);
      Job job;
      job.kind = JobKind::Frame;
      job.scene = std::move(r.scene);
      auto self = shared_from_this();
      job.done = [self, id](JobResult res) {
        asio::post(ws_executor(*self), [self, id, res = std::move(res)]() mutable {
          self->on_frame(id, std::move(res));
        });
      };
      server_.worker->submit(requester_, std::move(job));
    } catch (const Refusal& e) {
      send_error(id, e.status, e.message);
    }
    read();
  }

  static asio::any_io_executor ws_executor(StreamSession& s) { return s.ws_.get_executor(); }

  void send_error(std::uint64_t id, int status, const std::string& message) {
    Json j = Json::parse(error_body(message));
    j["type"] = "error";
    j["id"] = id;
    j["status"] = status;
    enqueue(false, j.dump());
  }

  void on_frame(std::uint64_t id, JobResult res) {
    if (closed_) return;
    if (res.status != 200) return send_error(id, res.status, res.error);
    if (res.state_json && res.state_key != sent_state_key_) {
      enqueue(false, *res.state_json);
      sent_state_key_ = res.state_key;
    }
    // The frame: a 40-byte little-endian header, then the pixels.
    std::string frame(kFrameHeaderBytes + res.rgba.size(), '\0');
    char* p = frame.data();
    const auto put32 = [&](std::size_t at, std::uint32_t v) {
      for (int k = 0; k < 4; ++k) p[at + k] = char((v >> (8 * k)) & 0xff);
    };
    const auto put64 = [&](std::size_t at, std::uint64_t v) {
      for (int k = 0; k < 8; ++k) p[at + k] = char((v >> (8 * k)) & 0xff);
    };
    const auto putf64 = [&](std::size_t at, double d) {
      std::uint64_t v;
      std::memcpy(&v, &d, 8);
      put64(at, v);
    };
    std::memcpy(p, "CLRF", 4);
    put32(4, std::uint32_t(id));
    put32(8, std::uint32_t(res.width));
    put32(12, std::uint32_t(res.height));
    putf64(16, res.kernel_ms);
    putf64(24, res.wall_ms);
    put64(32, res.samples);
    std::memcpy(p + kFrameHeaderBytes, res.rgba.data(), res.rgba.size());
    enqueue(true, std::move(frame));
  }

  void enqueue(bool binary, std::string data) {
    if (binary) {
      // A frame not yet on its way is superseded by this one.
      for (auto it = queue_.begin() + (writing_ ? 1 : 0); it != queue_.end();) {
        it = it->first ? queue_.erase(it) : it + 1;
      }
    }
    queue_.emplace_back(binary, std::move(data));
    if (!writing_) write_next();
  }

  void write_next() {
    writing_ = true;
    ws_.binary(queue_.front().first);
    ws_.async_write(asio::buffer(queue_.front().second),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      self->queue_.pop_front();
                      self->writing_ = false;
                      if (ec) {
                        self->closed_ = true;
                        self->server_.worker->cancel(self->requester_);
                        return;
                      }
                      if (!self->queue_.empty() && !self->closed_) self->write_next();
                    });
  }

  static constexpr std::size_t kFrameHeaderBytes = 40;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  Server::Impl& server_;
  std::uint64_t requester_;
  std::deque<std::pair<bool, std::string>> queue_;  // (binary, bytes)
  bool writing_ = false, closed_ = false;
  std::string sent_state_key_;
};

void HttpSession::become_stream(Request request) {
  std::make_shared<StreamSession>(stream_.release_socket(), server_)->start(std::move(request));
}

std::string canonical(const std::string& path) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::absolute(path).lexically_normal().string() : c.string();
}

std::string host_for_url(const std::string& host) {
  return host.find(':') != std::string::npos ? "[" + host + "]" : host;
}

}  // namespace

void Server::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;
    if (!ec) {
      // Frames and answers are written whole: without Nagle's algorithm a
      // small write is not held back waiting for the peer's delayed ACK.
      beast::error_code ignored;
      socket.set_option(tcp::no_delay(true), ignored);
      std::make_shared<HttpSession>(std::move(socket), *this)->start();
    }
    accept();
  });
}

std::string random_token() {
  std::random_device device;
  std::string token;
  static const char* hex = "0123456789abcdef";
  for (int i = 0; i < 8; ++i) {
    const std::uint32_t v = device();  // 32 bits each: 256 in all
    for (int k = 0; k < 8; ++k) token.push_back(hex[(v >> (4 * k)) & 0xf]);
  }
  return token;
}

Server::Server(ServeOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = std::move(options);
  const Scene& start = m.options.scene;
  if (m.options.port < 0 || m.options.port > 65535) {
    throw InputError("--port: " + std::to_string(m.options.port) + " is not in [0, 65535]");
  }
  Policy& p = m.policy;
  p.token = m.options.token.empty() ? random_token() : m.options.token;
  if (!m.options.data_dir.empty()) {
    std::error_code ec;
    if (!fs::is_directory(m.options.data_dir, ec)) {
      throw InputError("--data-dir: " + m.options.data_dir + " is not a folder");
    }
    p.data_dir = canonical(m.options.data_dir);
  }
  p.start_volume = volume_identity(start.volume.spec);
  if (!start.tf.path.empty())
    p.start_tf = canonical(start.tf.path.substr(0, start.tf.path.find('#')));
  m.scene = start;

  beast::error_code ec;
  const auto address = asio::ip::make_address(
      m.options.host == "localhost" ? std::string("127.0.0.1") : m.options.host, ec);
  if (ec) {
    throw InputError("--host: '" + m.options.host + "' is not an IP address (or localhost)");
  }
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(m.options.port));
  m.acceptor.open(endpoint.protocol(), ec);
  if (!ec) m.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) m.acceptor.bind(endpoint, ec);
  if (!ec) m.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw InputError("cannot listen on " + host_for_url(m.options.host) + ":" +
                     std::to_string(m.options.port) + ": " + ec.message());
  }
  m.port = m.acceptor.local_endpoint().port();
  const std::string port = std::to_string(m.port);
  p.allowed_hosts = {host_for_url(m.options.host) + ":" + port, "localhost:" + port};
  if (address.is_loopback()) {
    p.allowed_hosts.push_back("127.0.0.1:" + port);
    p.allowed_hosts.push_back("[::1]:" + port);
  }

  m.worker = std::make_unique<RenderWorker>(open_devices(start), m.options.cluster);
  // The starting scene must render: a missing file fails here, not later.
  std::promise<JobResult> loaded;
  Job job;
  job.kind = JobKind::Load;
  job.scene = start;
  job.done = [&loaded](JobResult r) { loaded.set_value(std::move(r)); };
  m.worker->submit(0, std::move(job));
  JobResult r = loaded.get_future().get();
  if (r.status != 200) throw InputError(r.error);
  m.accept();
}

Server::~Server() = default;

int Server::port() const { return impl_->port; }
const std::string& Server::token() const { return impl_->policy.token; }
std::string Server::url() const {
  return "http://" + host_for_url(impl_->options.host) + ":" + std::to_string(impl_->port) +
         "/?token=" + impl_->policy.token;
}

void Server::run() {
  // A handler that throws (out of memory, say) loses its connection, not
  // the server.
  for (;;) {
    try {
      impl_->ioc.run();
      return;
    } catch (...) {
    }
  }
}

void Server::stop() {
  asio::post(impl_->ioc, [m = impl_.get()] {
    beast::error_code ignored;
    m->acceptor.close(ignored);
    m->ioc.stop();
  });
  impl_->ioc.stop();
}

void follow_server(const ServeOptions& options) {
  // The same devices and options as rank 0's render thread (RenderWorker).
  SceneSession session = RenderWorker::make_session(open_devices(options.scene), options.cluster);
  session.follow();
}

}  // namespace clrender::serve
