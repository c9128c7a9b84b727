// Scene files (tools/clrender/scene_config.hpp) read the way the CLI reads
// them: CLI11's config mechanism with clrender's JSON formatter, into options
// of each kind the CLI has (strings, numbers, integers, repeatable strings,
// fixed-length vectors, flags). CLI11 refuses bad values with CLI::Error,
// which the CLI turns into its one-line message; nothing else may escape.
#include <CLI/CLI.hpp>

#include "fuzz_support.hpp"
#include "scene_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = clrender::fuzz::write_input(data, size, ".json");
  std::string volume = "builtin:coulomb", tf;
  double step = 0.5, azimuth = 0.0;
  int table_size = 256;
  std::vector<std::string> isos;
  std::vector<double> eye;
  bool no_skipping = false;
  CLI::App app;
  app.add_option("--volume", volume);
  app.add_option("--tf", tf);
  app.add_option("--step", step);
  app.add_option("--azimuth", azimuth);
  app.add_option("--table-size", table_size);
  app.add_option("--iso", isos);
  app.add_option("--eye", eye)->delimiter(',')->expected(3);
  app.add_flag("--no-empty-space-skipping", no_skipping);
  app.config_formatter(
      std::make_shared<clrender::cli::JsonSceneConfig>(std::filesystem::path(path).parent_path()));
  app.set_config("--scene");
  app.allow_config_extras(CLI::config_extras_mode::error);
  const char* argv[] = {"clrender", "--scene", path.c_str()};
  try {
    app.parse(3, const_cast<char**>(argv));
  } catch (const CLI::Error&) {
  }
  return 0;
}
