#pragma once
// Internal: the strict JSON parse shared by clrender's transfer-function
// format and ParaView presets, and the ParaView importer.
#include <clrender/transfer_function.hpp>
#include <nlohmann/json.hpp>
#include <string>

namespace clrender::io {

// Strict JSON (duplicate keys are errors); errors name `source`, one line.
nlohmann::json parse_strict_json(const std::string& text, const std::string& source);

// A ParaView preset file: a list of presets, or an object with RGBPoints or
// Points.
bool is_paraview_preset(const nlohmann::json& doc);

// The preset called `name` (empty: the file must hold exactly one).
TransferFunction paraview_preset_from_json(const nlohmann::json& doc, const std::string& source,
                                           const std::string& name);

}  // namespace clrender::io
