// The viewer's request rules (routes.hpp).
#include "routes.hpp"

#include <clrender/error.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "embedded_assets.hpp"

namespace clrender::serve {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  if (s.size() > 500) s = s.substr(0, 497) + "...";
  return s;
}

Routed respond(int status, const std::string& content_type, std::string body) {
  Routed r;
  r.status = status;
  r.content_type = content_type;
  r.body = std::move(body);
  return r;
}

Routed refuse(int status, const std::string& message) {
  return respond(status, "application/json", error_body(message));
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::optional<std::string> percent_decode(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = hex_value(s[i + 1]), lo = hex_value(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      out.push_back(char(hi * 16 + lo));
      i += 2;
    } else if (s[i] == '+') {
      out.push_back(' ');
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

// An image side from a query value: 1 .. kMaxImageSide.
std::optional<int> parse_side(const std::string& s) {
  if (s.empty() || s.size() > 5) return std::nullopt;
  int v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + (c - '0');
  }
  if (v < 1 || v > kMaxImageSide) return std::nullopt;
  return v;
}

bool host_allowed(const std::string& host, const Policy& policy) {
  for (const std::string& h : policy.allowed_hosts) {
    if (host == h) return true;
  }
  return false;
}

// `p` lies inside the folder `dir` (both canonical).
bool is_under(const fs::path& p, const fs::path& dir) {
  auto d = dir.begin(), q = p.begin();
  for (; d != dir.end(); ++d, ++q) {
    if (d->empty() && std::next(d) == dir.end()) break;  // a trailing separator
    if (q == p.end() || *q != *d) return false;
  }
  return q != p.end();
}

std::string canonical_or_empty(const std::string& path) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? std::string() : c.string();
}

bool file_allowed(const std::string& path, const std::string& start, const Policy& policy) {
  const std::string c = canonical_or_empty(path);
  if (c.empty()) return false;
  if (!start.empty() && c == start) return true;
  return !policy.data_dir.empty() && is_under(fs::path(c), fs::path(policy.data_dir));
}

std::string bearer_token(const Request& request) {
  const auto it = request.find(http::field::authorization);
  if (it == request.end()) return {};
  const std::string value(it->value());
  const std::string prefix = "Bearer ";
  if (value.size() <= prefix.size() || value.compare(0, prefix.size(), prefix) != 0) return {};
  return value.substr(prefix.size());
}

// JSON nested deeper than a scene ever is (the deepest, a preset list with
// its points, is 4) is refused before any parser sees it: writing or
// destroying a document a million arrays deep recurses once per level.
void check_nesting(const std::string& text, const std::string& source) {
  constexpr int kMaxDepth = 32;
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxDepth) {
        throw Refusal{400, source + ": JSON nested deeper than " + std::to_string(kMaxDepth)};
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

}  // namespace

std::string scene_keys_json() {
  const Scene defaults;
  Json keys = Json::array();
  for (const SceneKey& k : scene_keys()) {
    keys.push_back({{"name", k.name},
                    {"kind", to_string(k.kind)},
                    {"help", k.help},
                    {"choices", k.choices},
                    {"default", scene_value_text(defaults, k.name)}});
  }
  return keys.dump();
}

std::string error_body(const std::string& message) {
  return Json{{"error", one_line(message)}}.dump(-1, ' ', false, Json::error_handler_t::replace);
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= x ^ y;
  }
  return diff == 0;
}

std::optional<std::string> Target::get(const std::string& key) const {
  for (const auto& [k, v] : query) {
    if (k == key) return v;
  }
  return std::nullopt;
}

std::optional<Target> parse_target(const std::string& target) {
  Target t;
  const auto q = target.find('?');
  t.path = target.substr(0, q);
  if (q == std::string::npos) return t;
  const std::string query = target.substr(q + 1);
  std::size_t start = 0;
  while (start <= query.size()) {
    std::size_t end = query.find('&', start);
    if (end == std::string::npos) end = query.size();
    const std::string part = query.substr(start, end - start);
    if (!part.empty()) {
      const auto eq = part.find('=');
      auto key = percent_decode(part.substr(0, eq));
      auto value = percent_decode(eq == std::string::npos ? "" : part.substr(eq + 1));
      if (!key || !value) return std::nullopt;
      t.query.emplace_back(std::move(*key), std::move(*value));
    }
    start = end + 1;
  }
  return t;
}

std::optional<Asset> find_asset(const std::string& path) {
  const std::string name = path == "/" ? "index.html" : path.substr(path.empty() ? 0 : 1);
  if (path.empty() || path[0] != '/') return std::nullopt;
  for (const assets::EmbeddedFile& f : assets::embedded_www_files()) {
    if (name != f.name) continue;
    const std::string ext = fs::path(name).extension().string();
    std::string type = "application/octet-stream";
    if (ext == ".html") type = "text/html; charset=utf-8";
    if (ext == ".js") type = "text/javascript; charset=utf-8";
    if (ext == ".css") type = "text/css; charset=utf-8";
    if (ext == ".svg") type = "image/svg+xml";
    return Asset{f.name, type, f.data, f.size};
  }
  return std::nullopt;
}

std::string volume_identity(const std::string& spec) {
  if (spec.rfind("builtin:", 0) == 0) {
    const bool has_grid = spec.find(':', 8) != std::string::npos;
    return has_grid ? spec : spec + ":" + std::to_string(kDefaultBuiltinGrid);
  }
  const std::string c = canonical_or_empty(spec);
  return c.empty() ? spec : c;
}

void check_scene_files(const Scene& scene, const Policy& policy) {
  const std::string& spec = scene.volume.spec;
  if (spec.rfind("builtin:", 0) == 0) {
    if (volume_identity(spec) != policy.start_volume) {
      throw Refusal{403, "volume: " + spec + " is not the volume the server started with (" +
                             policy.start_volume + ")"};
    }
  } else if (!file_allowed(spec, policy.start_volume, policy)) {
    throw Refusal{403, "volume: " + spec +
                           " is neither the volume the server started with nor under --data-dir"};
  }
  if (!scene.tf.path.empty()) {
    const std::string file = scene.tf.path.substr(0, scene.tf.path.find('#'));
    if (!file_allowed(file, policy.start_tf, policy)) {
      throw Refusal{403, "tf: " + file +
                             " is neither the server's starting transfer function nor under "
                             "--data-dir"};
    }
  }
}

Scene parse_allowed_scene(const std::string& json, const std::string& source,
                          const Policy& policy) {
  check_nesting(json, source);
  Scene scene;
  try {
    scene = parse_scene(json, source, policy.data_dir);
  } catch (const std::exception& e) {
    throw Refusal{400, e.what()};
  }
  check_scene_files(scene, policy);
  return scene;
}

StreamRequest parse_stream_message(const std::string& text, const Policy& policy,
                                   std::uint64_t& id) {
  id = 0;
  check_nesting(text, "stream");
  Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    throw Refusal{400, "stream: a message is a JSON object {\"id\": N, \"scene\": {...}}"};
  }
  const auto id_it = j.find("id");
  if (id_it != j.end()) {
    if (!id_it->is_number_unsigned()) throw Refusal{400, "stream: id must be an unsigned integer"};
    id = id_it->get<std::uint64_t>();
  }
  for (const auto& item : j.items()) {
    if (item.key() != "id" && item.key() != "scene") {
      throw Refusal{400, "stream: unknown key '" + item.key() + "'"};
    }
  }
  const auto scene_it = j.find("scene");
  if (scene_it == j.end() || !scene_it->is_object()) {
    throw Refusal{400, "stream: scene must be an object in the scene format"};
  }
  StreamRequest r;
  r.id = id;
  r.scene = parse_allowed_scene(scene_it->dump(), "stream scene", policy);
  if (r.scene.settings.width > kMaxImageSide || r.scene.settings.height > kMaxImageSide) {
    throw Refusal{
        400, "stream scene: size: at most " + std::to_string(kMaxImageSide) + " pixels a side"};
  }
  return r;
}

Routed route(const Request& request, const Policy& policy) {
  try {
    // DNS rebinding: a page from another name that resolves here is refused.
    const auto host = request.find(http::field::host);
    if (host == request.end() || !host_allowed(std::string(host->value()), policy)) {
      return refuse(403, "Host is not this server's address");
    }
    const auto origin = request.find(http::field::origin);
    if (origin != request.end()) {
      const std::string o(origin->value());
      const std::string scheme = "http://";
      if (o.compare(0, scheme.size(), scheme) != 0 ||
          !host_allowed(o.substr(std::min(o.size(), scheme.size())), policy)) {
        return refuse(403, "Origin is not this server's page");
      }
    }
    if (request.payload_size() && *request.payload_size() > kMaxBodyBytes) {
      return refuse(413, "request body over 1 MiB");
    }
    if (request.body().size() > kMaxBodyBytes) return refuse(413, "request body over 1 MiB");
    const auto target = parse_target(std::string(request.target()));
    if (!target) return refuse(400, "malformed percent-encoding in the request target");
    const std::string& path = target->path;
    const bool api = path.rfind("/api/", 0) == 0;
    if (!api) {
      const auto asset = find_asset(path);
      if (!asset) return refuse(404, "not found");
      if (request.method() != http::verb::get) {
        return refuse(405, "the page's files take GET");
      }
      return respond(200, asset->content_type, std::string(asset->data, asset->size));
    }
    const std::string given = target->get("token").value_or(bearer_token(request));
    if (given.empty() || !constant_time_equal(given, policy.token)) {
      return refuse(401, "missing or wrong token");
    }
    const auto method = request.method();
    if (path == "/api/stream") {
      if (!boost::beast::websocket::is_upgrade(request)) {
        return refuse(400, "/api/stream is a WebSocket");
      }
      Routed r;
      r.action = Action::Stream;
      return r;
    }
    if (path == "/api/scene") {
      if (method == http::verb::get) {
        Routed r;
        r.action = Action::GetScene;
        return r;
      }
      if (method == http::verb::put) {
        Routed r;
        r.action = Action::PutScene;
        r.scene = parse_allowed_scene(request.body(), "PUT /api/scene", policy);
        return r;
      }
      return refuse(405, "/api/scene takes GET or PUT");
    }
    if (path == "/api/keys") {
      if (method != http::verb::get) return refuse(405, "/api/keys takes GET");
      return respond(200, "application/json", scene_keys_json());
    }
    if (path == "/api/render" || path == "/api/histogram") {
      if (method != http::verb::get) return refuse(405, path + " takes GET");
      Routed r;
      r.action = path == "/api/render" ? Action::Render : Action::Histogram;
      for (const char* key : {"width", "height"}) {
        const auto v = target->get(key);
        if (!v || r.action == Action::Histogram) continue;
        const auto side = parse_side(*v);
        if (!side) {
          return refuse(400, std::string(key) + " must be an integer in [1, " +
                                 std::to_string(kMaxImageSide) + "]");
        }
        (key[0] == 'w' ? r.width : r.height) = *side;
      }
      return r;
    }
    return refuse(404, "not found");
  } catch (const Refusal& r) {
    return refuse(r.status, r.message);
  } catch (const std::exception& e) {
    return refuse(400, e.what());
  }
}

}  // namespace clrender::serve
