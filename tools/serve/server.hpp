#pragma once
/// \file server.hpp
/// `clrender serve`: the browser viewer's HTTP and WebSocket server
/// (docs/viewer.md). A front end: requests become Scenes (parse_scene) and
/// the library renders them on one render thread. It writes nothing to the
/// standard streams; the caller prints url().
#include <clrender/cluster.hpp>
#include <clrender/scene.hpp>
#include <memory>
#include <string>

namespace clrender::serve {

struct ServeOptions {
  Scene scene;                     ///< the starting scene (its volume is the one allowed)
  std::string host = "127.0.0.1";  ///< the address to listen on
  int port = 8080;                 ///< 0: a free port
  std::string data_dir;            ///< scenes may name files under it (empty: none)
  std::string token;               ///< empty: a fresh random one (256 bits)
  /// Under mpirun: every frame is rendered over these ranks (rank 0 serves;
  /// the others run follow_server).
  std::shared_ptr<Cluster> cluster;
};

/// A rank other than 0 under mpirun: follows rank 0's renders until its
/// server stops.
void follow_server(const ServeOptions& options);

class Server {
 public:
  /// Checks the options, loads the starting scene (throws InputError when it
  /// cannot be rendered), opens the device and binds the port.
  explicit Server(ServeOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;
  const std::string& token() const;
  /// http://HOST:PORT/?token=TOKEN
  std::string url() const;
  /// Serves until stop(); returns then.
  void run();
  /// Thread-safe; run() returns soon after.
  void stop();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// A fresh token of 256 bits from std::random_device, as 64 hex digits.
std::string random_token();

}  // namespace clrender::serve
