// ParaView colour-map presets as transfer functions
// (host/io/paraview_preset.cpp, docs/transfer_function_format.md): opacity
// maps to attenuation -ln(1 - alpha) / OpacityUnit, colour spaces follow
// vtkColorTransferFunction, and bad presets fail with one line.
#include <gtest/gtest.h>

#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <string>

#include "volume_test_util.hpp"

using clrender::parse_transfer_function;
using clrender::TransferFunction;
using clrender::test::expect_input_error;
using clrender::test::TempDir;
using clrender::test::write_file;

namespace {

TransferFunction preset(const std::string& json) { return parse_transfer_function(json, "p.json"); }

void expect_rgb(glm::dvec3 got, glm::dvec3 want, double tol) {
  EXPECT_NEAR(got.r, want.r, tol);
  EXPECT_NEAR(got.g, want.g, tol);
  EXPECT_NEAR(got.b, want.b, tol);
}

TEST(ParaViewPreset, RgbPointsAreRescaledOntoTheDomainByDefault) {
  const TransferFunction tf = preset(
      R"({"Name": "a", "ColorSpace": "RGB", "RGBPoints": [-1, 0, 0, 1,  0, 0, 1, 0,  1, 1, 0, 0]})");
  EXPECT_FALSE(tf.domain().has_value());  // the volume's value range, as ParaView rescales
  expect_rgb(tf.color(0.0), {0, 0, 1}, 0.0);
  expect_rgb(tf.color(0.5), {0, 1, 0}, 0.0);
  expect_rgb(tf.color(0.75), {0.5, 0.5, 0}, 1e-12);
  expect_rgb(tf.color(1.0), {1, 0, 0}, 0.0);
}

TEST(ParaViewPreset, DataPositionsKeepTheRangeInDataUnits) {
  const TransferFunction tf = preset(
      R"({"Positions": "data", "RGBPoints": [-1000, 0, 0, 0,  3000, 1, 1, 1],
          "Points": [-1000, 0, 0.5, 0,  3000, 0.5, 0.5, 0]})");
  ASSERT_TRUE(tf.domain().has_value());
  EXPECT_EQ(tf.domain()->first, -1000.0);
  EXPECT_EQ(tf.domain()->second, 3000.0);
}

TEST(ParaViewPreset, OpacityBecomesMinusLogOfTransmittancePerOpacityUnit) {
  const std::string points = R"("RGBPoints": [0, 1, 1, 1,  1, 1, 1, 1],
      "Points": [0, 0, 0.5, 0,  0.5, 0.5, 0.5, 0,  1, 0.75, 0.5, 0])";
  const TransferFunction tf = preset("{" + points + "}");
  EXPECT_NEAR(tf.attenuation(0.0), 0.0, 1e-15);
  EXPECT_NEAR(tf.attenuation(0.5), std::log(2.0), 1e-12);
  EXPECT_NEAR(tf.attenuation(1.0), std::log(4.0), 1e-12);
  // Linear in opacity between nodes (sharpness 0, midpoint 0.5), sampled
  // every 1/32 of a segment: at a quarter, alpha = 0.125.
  EXPECT_NEAR(tf.attenuation(0.125), -std::log(1 - 0.125), 1e-12);
  // A ray through a constant region of length L (standard) then has
  // opacity 1 - (1 - alpha)^L, ParaView's rule for unit distance 1.
  const double L = 3.0;
  EXPECT_NEAR(1 - std::exp(-tf.attenuation(0.5) * L), 1 - std::pow(0.5, L), 1e-12);

  const TransferFunction tenth = preset(R"({"OpacityUnit": 0.1, )" + points + "}");
  EXPECT_NEAR(tenth.attenuation(0.5), std::log(2.0) / 0.1, 1e-12);
}

TEST(ParaViewPreset, MidpointAndSharpnessFollowVtkPiecewiseFunction) {
  auto alpha_at = [](const TransferFunction& tf, double x) {
    return 1.0 - std::exp(-tf.attenuation(x));
  };
  // Midpoint 0.25: half-way in opacity a quarter of the way along.
  const TransferFunction mid = preset(
      R"({"RGBPoints": [0, 1, 1, 1,  1, 1, 1, 1], "Points": [0, 0.2, 0.25, 0,  1, 0.6, 0.5, 0]})");
  EXPECT_NEAR(alpha_at(mid, 0.25), 0.4, 1e-12);
  EXPECT_NEAR(alpha_at(mid, 0.625), 0.5, 1e-12);  // 3/4 of the opacity rise
  // Sharpness 1: a step at the midpoint.
  const TransferFunction step = preset(
      R"({"RGBPoints": [0, 1, 1, 1,  1, 1, 1, 1], "Points": [0, 0.2, 0.5, 1,  1, 0.6, 0.5, 0]})");
  EXPECT_NEAR(alpha_at(step, 0.25), 0.2, 1e-12);
  EXPECT_NEAR(alpha_at(step, 0.75), 0.6, 1e-12);
}

TEST(ParaViewPreset, WithoutPointsOpacityIsParaViewsDefaultRamp) {
  const TransferFunction tf = preset(R"({"RGBPoints": [0, 1, 1, 1,  10, 1, 1, 1]})");
  EXPECT_NEAR(tf.attenuation(0.5), std::log(2.0), 1e-12);
  // Opacity 1 is capped at 1 - 1e-6: attenuation stays finite.
  EXPECT_NEAR(tf.attenuation(1.0), -std::log(1e-6), 1e-6);
}

TEST(ParaViewPreset, HsvInterpolatesHueAndWrapsWhenAsked) {
  const std::string red_blue = R"("ColorSpace": "HSV", "RGBPoints": [0, 1, 0, 0,  1, 0, 0, 1])";
  expect_rgb(preset("{" + red_blue + "}").color(0.5), {0, 1, 0}, 1e-12);  // hue 0 -> 2/3 via 1/3
  expect_rgb(preset(R"({"hsvWrap": true, )" + red_blue + "}").color(0.5), {1, 0, 1}, 1e-12);
}

TEST(ParaViewPreset, LabAndDivergingMatchPublishedMidpoints) {
  // CIELAB L* = 50 is sRGB grey 0.4663 (Y = 0.1842).
  const TransferFunction lab =
      preset(R"({"ColorSpace": "Lab", "RGBPoints": [0, 0, 0, 0,  1, 1, 1, 1]})");
  expect_rgb(lab.color(0.5), glm::dvec3(0.4663), 2e-3);
  // Moreland's cool-to-warm map (ParaView's default) has the white-ish
  // midpoint (221, 221, 221) / 255 (Moreland 2009, table 1).
  const TransferFunction cw = preset(R"({"ColorSpace": "Diverging",
      "RGBPoints": [0, 0.229806, 0.298718, 0.753683,  1, 0.705673, 0.0155562, 0.150233]})");
  expect_rgb(cw.color(0.5), glm::dvec3(221.0 / 255.0), 0.01);
  expect_rgb(cw.color(0.0), {0.229806, 0.298718, 0.753683}, 1e-9);
}

TEST(ParaViewPreset, StepHoldsEachColourToTheMidpoint) {
  const TransferFunction tf =
      preset(R"({"ColorSpace": "Step", "RGBPoints": [0, 1, 0, 0,  1, 0, 0, 1]})");
  expect_rgb(tf.color(0.25), {1, 0, 0}, 0.0);
  expect_rgb(tf.color(0.75), {0, 0, 1}, 0.0);
}

TEST(ParaViewPreset, PicksFromAListByNameThroughTheTfFlagsSyntax) {
  TempDir dir;
  const std::string path = dir.file("presets.json");
  write_file(path, R"([{"Name": "Reds", "RGBPoints": [0, 1, 0, 0,  1, 1, 0, 0]},
                       {"Name": "Blues", "RGBPoints": [0, 0, 0, 1,  1, 0, 0, 1]}])");
  expect_rgb(clrender::read_transfer_function(path + "#Blues").color(0.3), {0, 0, 1}, 0.0);
  expect_rgb(clrender::read_transfer_function(path + "#Reds").color(0.3), {1, 0, 0}, 0.0);
  expect_input_error([&] { clrender::read_transfer_function(path); },
                     {path, "holds 2 presets; choose one with FILE#Name (Reds, Blues)"});
  expect_input_error([&] { clrender::read_transfer_function(path + "#Greens"); },
                     {path, "no preset named 'Greens' (Reds, Blues)"});
  // A list of one needs no name.
  write_file(path, R"([{"Name": "Reds", "RGBPoints": [0, 1, 0, 0,  1, 1, 0, 0]}])");
  expect_rgb(clrender::read_transfer_function(path).color(0.3), {1, 0, 0}, 0.0);
}

TEST(ParaViewPreset, RefusesMalformedPresets) {
  auto bad = [](const std::string& json, const std::string& part) {
    expect_input_error([&] { preset(json); }, {"p.json: ", part});
  };
  bad(R"({"RGBPoints": [0, 1, 0]})", "RGBPoints must be a non-empty array of 4-number rows");
  bad(R"({"RGBPoints": [0, 1, 0, 0,  0, 1, 0, 0]})", "RGBPoints[4]: x = 0 does not increase");
  bad(R"({"RGBPoints": [0, 1, 0, 0,  1, 2, 0, 0]})", "RGBPoints[5] is outside [0, 1]");
  bad(R"({"RGBPoints": [0, 1, 0, "x"]})", "RGBPoints[3] must be a finite number");
  bad(R"({"RGBPoints": [0, 1, 0, 0]})", "span no range");
  bad(R"({"RGBPoints": [0, 1, 0, 0,  1, 1, 0, 0], "Points": [0, 1.5, 0.5, 0]})",
      "Points[1]: opacity is outside [0, 1]");
  bad(R"({"RGBPoints": [0, 1, 0, 0,  1, 1, 0, 0], "Colorspace": "RGB"})",
      "unknown key 'Colorspace'");
  bad(R"({"RGBPoints": [0, 1, 0, 0,  1, 1, 0, 0], "ColorSpace": "XYZ"})", "ColorSpace must be");
  bad(R"({"RGBPoints": [0, 1, 0, 0,  1, 1, 0, 0], "OpacityUnit": 0})", "OpacityUnit must be");
  bad(R"({"RGBPoints": [0, 1, 0, 0,  1, 1, 0, 0], "Positions": "world"})", "Positions must be");
  bad(R"({"IndexedColors": [1, 0, 0]})", "categorical presets are not supported");
  bad(R"({"ColorSpace": "RGB"})", "missing 'RGBPoints'");
  bad("[]", "the top level must be a JSON object");
  bad(R"([{"Name": "a", "RGBPoints": [0, 1, 0, 0]}, 3])", "[1] must be a preset object");
  bad(R"({"colors": [[0, 1, 1, 1]], "attenuation": [[0, 1]], "RGBPoints": [0, 1, 1, 1]})",
      "unknown key 'attenuation'");
}

TEST(BuiltinPresets, EveryPresetLoadsAndCtPresetsAreInHounsfieldUnits) {
  const auto presets = clrender::builtin_presets();
  ASSERT_EQ(presets.size(), 3u);
  for (const auto& p : presets) {
    const TransferFunction tf = clrender::builtin_preset(p.name);
    EXPECT_FALSE(p.description.empty());
    EXPECT_GT(tf.attenuation(1.0), 0.0) << p.name;
  }
  for (const char* ct : {"ct-skin", "ct-bone"}) {
    const TransferFunction tf = clrender::builtin_preset(ct);
    ASSERT_TRUE(tf.domain().has_value());
    EXPECT_EQ(tf.domain()->first, -1000.0);
    EXPECT_EQ(tf.domain()->second, 3000.0);
    EXPECT_EQ(tf.attenuation(0.0), 0.0);  // air is transparent
  }
  // Bone (1000 HU) is opaque in ct-bone, soft tissue (50 HU) transparent.
  const TransferFunction bone = clrender::builtin_preset("ct-bone");
  EXPECT_GT(bone.attenuation((1000.0 + 1000.0) / 4000.0), 10.0);
  EXPECT_EQ(bone.attenuation((50.0 + 1000.0) / 4000.0), 0.0);
  EXPECT_FALSE(clrender::builtin_preset("mri").domain().has_value());
  expect_input_error([] { clrender::builtin_preset("pet"); },
                     {"unknown preset 'pet' (built in: ct-skin, ct-bone, mri)"});
}

}  // namespace
