// clrender_claims: measures the paper's claims (tools/claims/claims.hpp) on
// the device and prints them as a table, optionally as JSON too. The gallery
// (tools/gallery.sh) runs it; tests/render/test_claims.cpp asserts the same
// measurements.
#include <CLI/CLI.hpp>
#include <clrender/error.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "claims.hpp"

using namespace clrender;
using namespace clrender::claims;
using nlohmann::json;

namespace {

json to_json(const Spread& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"min", s.min}, {"max", s.max}, {"std", s.std}};
}

json to_json(const IntegralPair& p) {
  return {{"standard", to_json(p.standard)}, {"scale_invariant", to_json(p.scale_invariant)}};
}

std::string range(const Spread& s) {
  char text[96];
  std::snprintf(text, sizeof text, "%.4f [%.4f..%.4f] sd %.4f", s.mean, s.min, s.max, s.std);
  return text;
}

void row(const std::string& claim, const std::string& what, const std::string& standard,
         const std::string& scale_invariant) {
  std::printf("%-8s %-34s %-36s %s\n", claim.c_str(), what.c_str(), standard.c_str(),
              scale_invariant.c_str());
}

std::string number(double v, const char* format = "%.4f") {
  char text[48];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  int size = 128;
  std::string json_path;
  CLI::App app{
      "clrender_claims: the paper's claims, measured on the device (CLRENDER_DEVICE and "
      "CLRENDER_DEVICE_TYPE choose it)"};
  app.add_option("--size", size, "image size (square)")
      ->capture_default_str()
      ->check(CLI::Range(16, 2048));
  app.add_option("--json", json_path, "also write the measurements to this JSON file");
  CLI11_PARSE(app, argc, argv);
  try {
    Device device;
    json j;
    std::printf("The paper's claims, measured at %dx%d on %s\n", size, size,
                device.description().c_str());
    std::printf(
        "(per-crossing opacity: mean [min..max] sd over the pixels whose rays cross the "
        "isosurface cleanly, 1 - (1 - alpha)^(1/crossings))\n\n");
    row("figure", "quantity", "standard", "scale-invariant");

    const CopiesClaim copies = measure_coulomb_copies(device, size);
    for (std::size_t k = 0; k < copies.scale.size(); ++k) {
      row("1(b,c)", "red, copy scaled " + number(copies.scale[k], "%.2f") + ": opacity",
          range(copies.per_crossing[k].standard), range(copies.per_crossing[k].scale_invariant));
    }
    const double ratio =
        copies.per_crossing[0].standard.mean / copies.per_crossing[2].standard.mean;
    row("1(b,c)", "max |dA| at corresponding pixels",
        number(copies.corresponding_max_diff_standard),
        number(copies.corresponding_max_diff_scale_invariant));
    row("1(b,c)", "opacity scale 1 / scale 1/4", number(ratio, "%.3f"),
        number(copies.per_crossing[0].scale_invariant.mean /
                   copies.per_crossing[2].scale_invariant.mean,
               "%.5f"));
    j["fig1_coulomb_copies"] = {
        {"iso_opacity", copies.iso_opacity},
        {"corresponding_pixels", copies.corresponding_pixels},
        {"corresponding_max_diff_standard", copies.corresponding_max_diff_standard},
        {"corresponding_max_diff_scale_invariant", copies.corresponding_max_diff_scale_invariant}};
    for (std::size_t k = 0; k < copies.scale.size(); ++k) {
      j["fig1_coulomb_copies"]["components"].push_back(
          {{"scale", copies.scale[k]}, {"per_crossing", to_json(copies.per_crossing[k])}});
    }

    const GradientClaim ml = measure_marschner_lobb(device, size);
    row("8(a,b)", "Marschner-Lobb 0.5: opacity", range(ml.per_crossing.standard),
        range(ml.per_crossing.scale_invariant));
    row("8(a,b)", "correlation with gradient's law",
        number(ml.standard_gradient_correlation, "%.3f"), "-");
    j["fig8ab_marschner_lobb"] = {
        {"iso_opacity", ml.iso_opacity},
        {"standard_gradient_correlation", ml.standard_gradient_correlation},
        {"per_crossing", to_json(ml.per_crossing)}};

    const RingClaim h = measure_hydrogen_ring(device, size);
    row("8(c,d)", "hydrogen ring: opacity", range(h.ring.standard), range(h.ring.scale_invariant));
    row("8(c,d)", "hydrogen lobes: opacity", range(h.lobes.standard),
        range(h.lobes.scale_invariant));
    row("8(c,d)", "mean ring / mean lobes", number(h.ring.standard.mean / h.lobes.standard.mean),
        number(h.ring.scale_invariant.mean / h.lobes.scale_invariant.mean, "%.5f"));
    j["fig8cd_hydrogen"] = {
        {"iso_opacity", h.iso_opacity}, {"ring", to_json(h.ring)}, {"lobes", to_json(h.lobes)}};

    const std::vector<StackError> stack =
        measure_isosurface_stack(device, size, {3, 6, 12, 24, 48});
    for (const StackError& e : stack) {
      row("3(a,b)", std::to_string(e.isosurfaces) + " isosurfaces vs constant: |dA|", "-",
          "mean " + number(e.mean_abs, "%.2e") + ", max " + number(e.max_abs, "%.3f"));
      j["fig3_isosurface_stack"].push_back(
          {{"isosurfaces", e.isosurfaces}, {"mean_abs", e.mean_abs}, {"max_abs", e.max_abs}});
    }

    std::printf("\n%-8s %-34s %-36s %s\n", "figure", "backlight: luminance over ambient", "phong",
                "transmissive");
    for (const glm::dvec3 light : {glm::dvec3(0.2, 0.3, -1.0), glm::dvec3(0.0, 0.0, -1.0)}) {
      const BacklightClaim b = measure_backlight(device, size, light);
      const std::string name = "light " + number(light.x, "%g") + "," + number(light.y, "%g") +
                               "," + number(light.z, "%g");
      row("6", name + " (ambient " + number(b.ambient_mean) + ")", range(b.phong_gain),
          range(b.transmissive_gain));
      j["fig6_backlight"].push_back({{"light", {light.x, light.y, light.z}},
                                     {"pixels", b.pixels},
                                     {"ambient_mean", b.ambient_mean},
                                     {"phong_gain", to_json(b.phong_gain)},
                                     {"transmissive_gain", to_json(b.transmissive_gain)}});
    }

    if (!json_path.empty()) {
      j["size"] = size;
      j["device"] = device.description();
      std::ofstream out(json_path);
      out << j.dump(2) << "\n";
      if (!out) throw InputError("--json: cannot write " + json_path);
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "clrender_claims: " << e.what() << std::endl;
    return 1;
  }
}
