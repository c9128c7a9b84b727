// Scene JSON (host/scene/scene_json.cpp) read by the library's parser from
// memory, as `clrender --scene`, the viewer and the bindings read it. A
// scene that parses must also write out and read back (the writer's output
// is the format); a refusal is an InputError, nothing else may escape.
#include <clrender/error.hpp>
#include <clrender/scene.hpp>
#include <optional>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::optional<clrender::Scene> scene;
  try {
    scene = clrender::parse_scene(text, "fuzz.json", "/scenes");
  } catch (const clrender::InputError&) {
    return 0;
  }
  clrender::SceneWriteOptions compact;
  compact.pretty = false;
  for (const clrender::SceneWriteOptions& options : {clrender::SceneWriteOptions{}, compact}) {
    try {
      (void)clrender::parse_scene(clrender::scene_to_json(*scene, options), "written", "");
    } catch (const clrender::InputError&) {
      std::abort();  // the writer wrote what the reader refuses
    }
  }
  return 0;
}
