#pragma once
// The viewer's HTTP rules as plain functions of a request: which requests
// are refused (Host, Origin, token, size, path) and what the others ask for.
// No sockets and no rendering here, so the tests and the fuzz target can
// drive it with any bytes (tests/serve/test_serve_routes.cpp,
// tests/fuzz/fuzz_serve_request.cpp).
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>
#include <clrender/scene.hpp>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace clrender::serve {

namespace http = boost::beast::http;
using Request = http::request<http::string_body>;

/// Largest request body (and WebSocket message) accepted: 1 MiB; more is 413.
constexpr std::uint64_t kMaxBodyBytes = 1 << 20;
/// Largest image side a request may ask for.
constexpr int kMaxImageSide = 4096;

/// What a request may reach, fixed when the server starts.
struct Policy {
  std::string token;
  /// `Host` values accepted ("127.0.0.1:8080", "localhost:8080"); an
  /// `Origin`, when present, must be "http://" + one of them.
  std::vector<std::string> allowed_hosts;
  /// The volume the server started with, as volume_identity() gives it.
  std::string start_volume;
  std::string start_tf;  ///< its transfer-function file's canonical path, if any
  /// Canonical --data-dir, empty when none: files under it may be named.
  std::string data_dir;
};

/// A refusal: an HTTP status and one line for {"error": ...}.
struct Refusal {
  int status;
  std::string message;
};

enum class Action {
  Respond,    ///< `status`, `content_type`, `body` are the whole answer
  GetScene,   ///< the current scene as JSON
  PutScene,   ///< `scene` (checked against the policy) should become current
  Render,     ///< a PNG of the current scene at `width` x `height` (0: the scene's)
  Histogram,  ///< the current volume's histogram
  Stream,     ///< a WebSocket upgrade of /api/stream, allowed
};

struct Routed {
  Action action = Action::Respond;
  int status = 200;
  std::string content_type;
  std::string body;
  std::optional<Scene> scene;
  int width = 0, height = 0;
};

/// A JSON error body: {"error": "one line"}.
std::string error_body(const std::string& message);

/// Decides what `request` gets. Never throws (every fault is a status).
Routed route(const Request& request, const Policy& policy);

/// The embedded page file a path names ("/" is index.html), or null.
struct Asset {
  std::string name, content_type;
  const char* data;
  std::size_t size;
};
std::optional<Asset> find_asset(const std::string& path);

/// A scene from JSON text with the policy's file rules applied: relative
/// paths are taken under the data folder (else the working directory).
/// Throws Refusal (400 for malformed or invalid, 403 for a file outside).
Scene parse_allowed_scene(const std::string& json, const std::string& source, const Policy& policy);

/// Throws Refusal 403 when the scene names a volume or transfer-function
/// file the policy does not allow.
void check_scene_files(const Scene& scene, const Policy& policy);

/// GET /api/keys: the scene format's keys as a JSON array of {name, kind
/// (value, list, vector3, switch), help, choices, default}; the page's
/// menus list their choices.
std::string scene_keys_json();

/// One message of /api/stream: {"id": N, "scene": {...}} (docs/viewer.md).
struct StreamRequest {
  std::uint64_t id = 0;
  Scene scene;
};
/// Throws Refusal (400/403) for a malformed message, with the id when one
/// could be read (else 0) in `id`.
StreamRequest parse_stream_message(const std::string& text, const Policy& policy,
                                   std::uint64_t& id);

/// What a volume spec names, for comparing scenes with the starting one:
/// builtin:NAME:N (the default grid written out), or a file's canonical
/// path (symbolic links resolved).
std::string volume_identity(const std::string& spec);

/// Whether two strings are equal, in time that does not depend on where they
/// differ (for the token).
bool constant_time_equal(const std::string& a, const std::string& b);

/// `path` and the decoded query parameters of a request target; nullopt when
/// its percent-encoding is malformed.
struct Target {
  std::string path;
  std::vector<std::pair<std::string, std::string>> query;
  std::optional<std::string> get(const std::string& key) const;
};
std::optional<Target> parse_target(const std::string& target);

}  // namespace clrender::serve
