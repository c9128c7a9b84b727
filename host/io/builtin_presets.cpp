// Built-in transfer-function presets, kept as ParaView preset JSON so they go
// through the same importer as users' files (docs/transfer_function_format.md).
#include <clrender/error.hpp>
#include <clrender/io.hpp>

namespace clrender {
namespace {

struct BuiltinPreset {
  const char* name;
  const char* description;
  const char* json;
};

// CT presets are in Hounsfield units ("Positions": "data"); the MRI one is
// normalised to the volume's value range. "OpacityUnit" 0.05: a preset
// opacity is reached over 5 % of the domain (scale-invariant) or 0.05 world
// units (standard).
constexpr BuiltinPreset kPresets[] = {
    {"ct-skin", "CT, Hounsfield units: skin at the air/tissue boundary, bone faintly",
     R"({"Name": "ct-skin", "ColorSpace": "RGB", "Positions": "data", "OpacityUnit": 0.05,
         "RGBPoints": [-1000, 0.0, 0.0, 0.0,  -500, 0.74, 0.46, 0.36,  0, 0.93, 0.72, 0.6,
                        300, 1.0, 0.94, 0.84,  3000, 1.0, 1.0, 1.0],
         "Points": [-1000, 0, 0.5, 0,  -650, 0, 0.5, 0,  -350, 0.6, 0.5, 0,  200, 0.6, 0.5, 0,
                     500, 0.9, 0.5, 0,  3000, 0.9, 0.5, 0]})"},
    {"ct-bone", "CT, Hounsfield units: bone opaque, soft tissue transparent",
     R"({"Name": "ct-bone", "ColorSpace": "RGB", "Positions": "data", "OpacityUnit": 0.05,
         "RGBPoints": [-1000, 0.0, 0.0, 0.0,  150, 0.55, 0.25, 0.15,  400, 0.88, 0.6, 0.3,
                        1000, 1.0, 0.95, 0.85,  3000, 1.0, 1.0, 1.0],
         "Points": [-1000, 0, 0.5, 0,  150, 0, 0.5, 0,  400, 0.8, 0.5, 0,  3000, 0.95, 0.5, 0]})"},
    {"mri", "MRI, normalised to the value range: background transparent, tissue warm grey",
     R"({"Name": "mri", "ColorSpace": "Lab", "OpacityUnit": 0.05,
         "RGBPoints": [0, 0.0, 0.0, 0.0,  0.15, 0.45, 0.3, 0.25,  0.5, 0.9, 0.75, 0.65,
                       1, 1.0, 1.0, 1.0],
         "Points": [0, 0, 0.5, 0,  0.1, 0, 0.5, 0,  0.3, 0.7, 0.5, 0,  1, 0.9, 0.5, 0]})"},
};

}  // namespace

std::vector<PresetInfo> builtin_presets() {
  std::vector<PresetInfo> out;
  for (const BuiltinPreset& p : kPresets) out.push_back({p.name, p.description});
  return out;
}

TransferFunction builtin_preset(const std::string& name) {
  std::string names;
  for (const BuiltinPreset& p : kPresets) {
    if (name == p.name) return parse_transfer_function(p.json, std::string("preset ") + p.name);
    names += (names.empty() ? "" : ", ") + std::string(p.name);
  }
  throw InputError("--tf-preset: unknown preset '" + name + "' (built in: " + names + ")");
}

}  // namespace clrender
