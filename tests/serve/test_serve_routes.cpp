// The viewer's request rules without sockets (tools/serve/routes.hpp): Host
// and Origin checks, the token, 404 for anything but the page's files, 413,
// and the scene's file rules.
#include <gtest/gtest.h>

#include <algorithm>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "routes.hpp"

namespace clrender::serve {
namespace {

namespace fs = std::filesystem;

Policy policy() {
  Policy p;
  p.token = "0123456789abcdef0123456789abcdef";
  p.allowed_hosts = {"127.0.0.1:8080", "localhost:8080"};
  p.start_volume = "builtin:marschner-lobb:32";
  return p;
}

Request make(http::verb verb, const std::string& target, const std::string& body = "",
             bool with_token = false) {
  Request r{verb, target, 11};
  r.set(http::field::host, "127.0.0.1:8080");
  if (with_token) r.set(http::field::authorization, "Bearer " + policy().token);
  r.body() = body;
  r.prepare_payload();
  return r;
}

int status(const Request& r, const Policy& p = policy()) { return route(r, p).status; }

std::string error_of(const Routed& r) {
  return nlohmann::json::parse(r.body).at("error").get<std::string>();
}

TEST(ServeRoutes, PageFilesAreServedWithoutToken) {
  for (const char* path : {"/", "/index.html", "/viewer.js", "/viewer.css"}) {
    const Routed r = route(make(http::verb::get, path), policy());
    EXPECT_EQ(r.action, Action::Respond) << path;
    EXPECT_EQ(r.status, 200) << path;
    EXPECT_FALSE(r.body.empty()) << path;
  }
  EXPECT_NE(route(make(http::verb::get, "/"), policy()).content_type.find("text/html"),
            std::string::npos);
}

TEST(ServeRoutes, EveryOtherPathIsNotFoundIncludingTraversal) {
  for (const char* path :
       {"/nothing", "/../etc/passwd", "/%2e%2e/etc/passwd", "/..%2fetc%2fpasswd", "//viewer.js",
        "/./viewer.js", "/viewer.js/", "/viewer.js%00", "/VIEWER.JS", "/index.html/..",
        "/%76iewer.js", "..", "*", "/api", "/api/", "/api/nothing?token=x"}) {
    const int s = status(make(http::verb::get, path));
    // /api/ paths without the token are 401 before they are looked up.
    if (std::string(path).rfind("/api/", 0) == 0) {
      EXPECT_EQ(s, 401) << path;
    } else {
      EXPECT_EQ(s, 404) << path;
    }
  }
  EXPECT_EQ(status(make(http::verb::get, "/api/nothing", "", true)), 404);
  EXPECT_EQ(status(make(http::verb::get, "/api/../viewer.js", "", true)), 404);
}

TEST(ServeRoutes, ApiNeedsTheTokenAsBearerOrQuery) {
  const Policy p = policy();
  EXPECT_EQ(status(make(http::verb::get, "/api/scene")), 401);
  EXPECT_EQ(status(make(http::verb::get, "/api/scene?token=wrong")), 401);
  EXPECT_EQ(status(make(http::verb::get, "/api/scene?token=" + p.token.substr(1))), 401);
  EXPECT_EQ(status(make(http::verb::get, "/api/scene?token=" + p.token + "0")), 401);
  EXPECT_EQ(route(make(http::verb::get, "/api/scene?token=" + p.token), p).action,
            Action::GetScene);
  EXPECT_EQ(route(make(http::verb::get, "/api/scene", "", true), p).action, Action::GetScene);
  Request basic = make(http::verb::get, "/api/scene");
  basic.set(http::field::authorization, "Basic " + p.token);
  EXPECT_EQ(status(basic), 401);
  for (const char* path : {"/api/render", "/api/histogram", "/api/stream"}) {
    EXPECT_EQ(status(make(http::verb::get, path)), 401) << path;
  }
}

TEST(ServeRoutes, ForeignHostOrOriginIsForbidden) {
  Request r = make(http::verb::get, "/");
  r.set(http::field::host, "evil.example:8080");
  EXPECT_EQ(status(r), 403);
  r.set(http::field::host, "127.0.0.1:8081");
  EXPECT_EQ(status(r), 403);
  r.erase(http::field::host);
  EXPECT_EQ(status(r), 403);
  r.set(http::field::host, "localhost:8080");
  EXPECT_EQ(status(r), 200);

  Request o = make(http::verb::get, "/api/scene", "", true);
  o.set(http::field::origin, "http://evil.example");
  EXPECT_EQ(status(o), 403);
  o.set(http::field::origin, "http://127.0.0.1:8080.evil.example");
  EXPECT_EQ(status(o), 403);
  o.set(http::field::origin, "null");
  EXPECT_EQ(status(o), 403);
  o.set(http::field::origin, "https://127.0.0.1:8080");
  EXPECT_EQ(status(o), 403);
  o.set(http::field::origin, "http://127.0.0.1:8080");
  EXPECT_EQ(status(o), 200);
  o.set(http::field::origin, "http://localhost:8080");
  EXPECT_EQ(status(o), 200);
}

TEST(ServeRoutes, BodyOverOneMebibyteIsTooLarge) {
  EXPECT_EQ(status(make(http::verb::put, "/api/scene", std::string((1 << 20) + 1, ' '), true)),
            413);
  // Exactly 1 MiB is read (and here refused as a scene, not for its size).
  EXPECT_EQ(status(make(http::verb::put, "/api/scene", std::string(1 << 20, ' '), true)), 400);
}

TEST(ServeRoutes, MalformedScenesAre400WithOneLine) {
  for (const char* body :
       {"", "{", "[]", "{\"azimut\": 3}", "{\"azimuth\": \"left\"}", "{\"size\": \"0x0\"}",
        "{\"zoom\": -1}", "{\"step\": {}}", "{\"tf\": {\"colors\": 3}}", "\xff\xfe{}"}) {
    const Routed r = route(make(http::verb::put, "/api/scene", body, true), policy());
    EXPECT_EQ(r.status, 400) << body;
    const std::string e = error_of(r);
    EXPECT_FALSE(e.empty()) << body;
    EXPECT_EQ(e.find('\n'), std::string::npos) << body;
  }
  const Routed ok =
      route(make(http::verb::put, "/api/scene",
                 "{\"volume\": \"builtin:marschner-lobb:32\", \"azimuth\": 40}", true),
            policy());
  ASSERT_EQ(ok.action, Action::PutScene) << ok.body;
  EXPECT_EQ(ok.scene->camera.azimuth_deg, 40);
}

TEST(ServeRoutes, SceneMayNameOnlyTheStartingVolumeOrDataDirFiles) {
  const fs::path dir = fs::temp_directory_path() / "clrender_serve_routes";
  fs::create_directories(dir / "data");
  std::ofstream(dir / "data" / "v.nrrd") << "x";
  std::ofstream(dir / "outside.nrrd") << "x";
  std::ofstream(dir / "data" / "tf.json") << "{}";
  fs::remove(dir / "data" / "link.nrrd");
  fs::create_symlink(dir / "outside.nrrd", dir / "data" / "link.nrrd");
  Policy p = policy();
  p.data_dir = fs::canonical(dir / "data").string();
  const auto put = [&](const std::string& json) {
    return route(make(http::verb::put, "/api/scene", json, true), p).status;
  };
  EXPECT_EQ(put(R"({"volume": "builtin:marschner-lobb:32"})"), 200);
  EXPECT_EQ(put(R"({"volume": "builtin:marschner-lobb:2000"})"), 403);
  EXPECT_EQ(put(R"({"volume": "builtin:marschner-lobb"})"), 403);  // :128, not :32
  Policy q = p;
  q.start_volume = volume_identity("builtin:marschner-lobb");
  EXPECT_EQ(route(make(http::verb::put, "/api/scene", R"({"volume": "builtin:marschner-lobb:128"})",
                       true),
                  q)
                .status,
            200);
  EXPECT_EQ(put(R"({"volume": "builtin:coulomb"})"), 403);
  EXPECT_EQ(put(R"({"volume": "/etc/passwd", "raw-dims": [2, 2, 2]})"), 403);
  EXPECT_EQ(put("{\"volume\": \"" + (dir / "outside.nrrd").string() + "\"}"), 403);
  EXPECT_EQ(put("{\"volume\": \"" + (dir / "data" / "v.nrrd").string() + "\"}"), 200);
  EXPECT_EQ(put(R"({"volume": "v.nrrd"})"), 200);  // relative to the data folder
  EXPECT_EQ(put(R"({"volume": "../outside.nrrd"})"), 403);
  EXPECT_EQ(put(R"({"volume": "link.nrrd"})"), 403);  // a link out of the folder
  EXPECT_EQ(put("{\"volume\": \"" + (dir / "data").string() + "\"}"), 403);  // the folder itself
  EXPECT_EQ(put(R"({"volume": "builtin:marschner-lobb:32", "tf": "/etc/passwd"})"), 403);
  EXPECT_EQ(put(R"({"volume": "builtin:marschner-lobb:32", "tf": "tf.json#x"})"), 200);
  fs::remove_all(dir);
}

TEST(ServeRoutes, RenderSizeIsChecked) {
  const auto r = [](const std::string& q) {
    return route(make(http::verb::get, "/api/render" + q, "", true), policy());
  };
  EXPECT_EQ(r("?width=64&height=32").width, 64);
  EXPECT_EQ(r("?width=64&height=32").height, 32);
  EXPECT_EQ(r("").action, Action::Render);
  for (const char* q : {"?width=0", "?width=-1", "?width=4097", "?height=abc", "?width=1e3",
                        "?width=99999999999", "?width=", "?width=%zz"}) {
    EXPECT_EQ(r(q).status, 400) << q;
  }
}

// The page's menus come from the key table: GET /api/keys lists every key,
// with the choices of those that take one of a few values.
TEST(ServeRoutes, KeysAreTheLibrarysKeyTableWithTheirChoices) {
  EXPECT_EQ(status(make(http::verb::get, "/api/keys")), 401);
  EXPECT_EQ(status(make(http::verb::put, "/api/keys", "", true)), 405);
  const Routed r = route(make(http::verb::get, "/api/keys", "", true), policy());
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "application/json");
  const nlohmann::json keys = nlohmann::json::parse(r.body);
  const std::vector<clrender::SceneKey> table = clrender::scene_keys();
  ASSERT_EQ(keys.size(), table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(keys[i].at("name"), table[i].name);
    EXPECT_EQ(keys[i].at("choices").get<std::vector<std::string>>(), table[i].choices);
  }
  const auto integral = std::find_if(keys.begin(), keys.end(),
                                     [](const nlohmann::json& k) { return k["name"] == "integral"; });
  ASSERT_NE(integral, keys.end());
  EXPECT_EQ((*integral)["choices"], nlohmann::json::array({"scale-invariant", "standard"}));
  EXPECT_EQ((*integral)["default"], "scale-invariant");
}

TEST(ServeRoutes, StreamMessagesAreChecked) {
  std::uint64_t id = 0;
  const Policy p = policy();
  const auto refused = [&](const std::string& text) {
    try {
      parse_stream_message(text, p, id);
    } catch (const Refusal& r) {
      return r.status;
    }
    return 200;
  };
  EXPECT_EQ(refused("not json"), 400);
  EXPECT_EQ(refused("[]"), 400);
  EXPECT_EQ(refused(R"({"id": -1, "scene": {}})"), 400);
  EXPECT_EQ(refused(R"({"id": 3})"), 400);
  EXPECT_EQ(id, 3u);
  EXPECT_EQ(refused(R"({"id": 4, "scene": {"volume": "builtin:coulomb"}})"), 403);
  EXPECT_EQ(
      refused(R"({"id": 5, "scene": {"volume": "builtin:marschner-lobb:32", "size": "5000x5"}})"),
      400);
  EXPECT_EQ(refused(R"({"id": 6, "scene": {"volume": "builtin:marschner-lobb:32"}, "x": 1})"), 400);
  EXPECT_EQ(refused(R"({"id": 8, "scene": {"tf": )" + std::string(500000, '[')), 400);
  // Brackets inside strings are text, not nesting.
  EXPECT_EQ(
      refused(
          R"({"id": 9, "scene": {"volume": "builtin:marschner-lobb:32", "title": "\"[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[["}})"),
      200);
  const StreamRequest ok = parse_stream_message(
      R"({"id": 7, "scene": {"volume": "builtin:marschner-lobb:32", "size": "64x48"}})", p, id);
  EXPECT_EQ(ok.id, 7u);
  EXPECT_EQ(ok.scene.settings.width, 64);
}

TEST(ServeRoutes, TargetQueryIsPercentDecoded) {
  const auto t = parse_target("/api/render?a=%41b+c&token=x%2By&&empty");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->path, "/api/render");
  EXPECT_EQ(t->get("a"), "Ab c");
  EXPECT_EQ(t->get("token"), "x+y");
  EXPECT_EQ(t->get("empty"), "");
  EXPECT_FALSE(parse_target("/?a=%4"));
  EXPECT_FALSE(parse_target("/?a=%g0"));
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("abc", "abcd"));
  EXPECT_FALSE(constant_time_equal("", "a"));
}

}  // namespace
}  // namespace clrender::serve
