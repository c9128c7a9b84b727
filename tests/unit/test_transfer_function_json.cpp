// Transfer-function JSON: what parses, and that every fault is reported on one
// line naming the file and the field.

#include <gtest/gtest.h>
#include <unistd.h>

#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

namespace clrender {
namespace {

namespace fs = std::filesystem;

// A scratch folder per test, removed afterwards.
class TransferFunctionJson : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("clrender-tfjson-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  std::string write(const std::string& text, const std::string& name = "tf.json") {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }

  // The message of the InputError that reading `text` from a file throws.
  std::string error_for(const std::string& text) { return error_reading(write(text)); }

  static std::string error_reading(const std::string& path) {
    try {
      read_transfer_function(path);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError for " << path;
    return "";
  }

  std::string path() const { return (dir_ / "tf.json").string(); }

  fs::path dir_;
};

// Passes when `message` holds every one of `parts` and is a single line.
::testing::AssertionResult names(const std::string& message,
                                 std::initializer_list<std::string> parts) {
  if (message.find('\n') != std::string::npos) {
    return ::testing::AssertionFailure() << "message spans lines: " << message;
  }
  for (const std::string& part : parts) {
    if (message.find(part) == std::string::npos) {
      return ::testing::AssertionFailure() << "'" << part << "' not in: " << message;
    }
  }
  return ::testing::AssertionSuccess();
}

// A valid document with `colors` and `attenuation` in place.
std::string doc(const std::string& colors, const std::string& attenuation,
                const std::string& extra = "") {
  return "{\"colors\": " + colors + ", \"attenuation\": " + attenuation + extra + "}";
}

const char* const kColors = R"([{"x": 0, "rgb": [0, 0, 0]}, {"x": 1, "rgb": [1, 1, 1]}])";
const char* const kTau = R"([{"x": 0, "tau": 0}, {"x": 1, "tau": 2}])";

TEST_F(TransferFunctionJson, ReadsFullFileWithAllFields) {
  const std::string file = write(R"({
    "domain": [10, 20],
    "positions": "normalized",
    "colors": [{"x": 0.0, "rgb": [0.1, 0.2, 0.3]}, {"x": 0.5, "rgb": [0.4, 0.5, 0.6]},
               {"x": 1.0, "rgb": [0.7, 0.8, 0.9]}],
    "attenuation": [{"x": 0.0, "tau": 0.0}, {"x": 0.25, "tau": 1.5}, {"x": 1.0, "tau": 8}],
    "isosurfaces": [{"value": 15, "opacity": 0.3, "color": [1, 0, 0]}]
  })");
  const TransferFunction tf = read_transfer_function(file);
  ASSERT_TRUE(tf.domain().has_value());
  EXPECT_DOUBLE_EQ(tf.domain()->first, 10.0);
  EXPECT_DOUBLE_EQ(tf.domain()->second, 20.0);
  ASSERT_EQ(tf.color_points().size(), 3u);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].x, 0.5);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].rgb.r, 0.4);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].rgb.g, 0.5);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].rgb.b, 0.6);
  EXPECT_DOUBLE_EQ(tf.color_points()[2].rgb.b, 0.9);
  ASSERT_EQ(tf.attenuation_points().size(), 3u);
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[1].x, 0.25);
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[1].tau, 1.5);
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[2].tau, 8.0);
  ASSERT_EQ(tf.isosurfaces().size(), 1u);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].value, 15.0);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].opacity, 0.3);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].rgb.r, 1.0);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].rgb.g, 0.0);
  // The parsed points drive the piecewise-linear functions.
  EXPECT_NEAR(tf.attenuation(0.125), 0.75, 1e-12);
  EXPECT_NEAR(tf.color(0.75).g, 0.65, 1e-12);
}

TEST_F(TransferFunctionJson, OmitsOptionalFields) {
  const TransferFunction tf = parse_transfer_function(doc(kColors, kTau), "t");
  EXPECT_FALSE(tf.domain().has_value());
  EXPECT_TRUE(tf.isosurfaces().empty());
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[1].tau, 2.0);
}

TEST_F(TransferFunctionJson, ParsesCompactRows) {
  const TransferFunction tf = parse_transfer_function(
      doc("[[0, 0.1, 0.2, 0.3], [1, 0.4, 0.5, 0.6]]", "[[0, 0], [0.5, 3], [1, 4]]"), "t");
  ASSERT_EQ(tf.color_points().size(), 2u);
  EXPECT_DOUBLE_EQ(tf.color_points()[0].rgb.g, 0.2);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].x, 1.0);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].rgb.b, 0.6);
  ASSERT_EQ(tf.attenuation_points().size(), 3u);
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[1].x, 0.5);
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[1].tau, 3.0);
}

TEST_F(TransferFunctionJson, ParsesHexColours) {
  const TransferFunction tf =
      parse_transfer_function(doc(R"([{"x": 0, "rgb": "#ff8000"}, [1, "#00FFcc"]])", kTau), "t");
  EXPECT_DOUBLE_EQ(tf.color_points()[0].rgb.r, 1.0);
  EXPECT_DOUBLE_EQ(tf.color_points()[0].rgb.g, 128.0 / 255.0);
  EXPECT_DOUBLE_EQ(tf.color_points()[0].rgb.b, 0.0);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].rgb.g, 1.0);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].rgb.b, 204.0 / 255.0);
}

TEST_F(TransferFunctionJson, MapsDataPositionsThroughDomain) {
  const TransferFunction tf = parse_transfer_function(
      R"({"domain": [100, 300], "positions": "data",
          "colors": [[100, 0, 0, 0], [300, 1, 1, 1]],
          "attenuation": [{"x": 100, "tau": 0}, {"x": 150, "tau": 1}, {"x": 300, "tau": 2}],
          "isosurfaces": [{"value": 200, "opacity": 0.5}]})",
      "t");
  EXPECT_DOUBLE_EQ(tf.color_points()[0].x, 0.0);
  EXPECT_DOUBLE_EQ(tf.color_points()[1].x, 1.0);
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[1].x, 0.25);
  EXPECT_DOUBLE_EQ(tf.attenuation_points()[2].x, 1.0);
  // Isovalues are data units in either mode, so they are not mapped.
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].value, 200.0);
  EXPECT_DOUBLE_EQ(tf.domain()->first, 100.0);
}

TEST_F(TransferFunctionJson, ParsesIsosurfaces) {
  const TransferFunction tf = parse_transfer_function(
      doc(kColors, kTau,
          R"(, "isosurfaces": [{"value": -3.5, "opacity": 1, "color": "#ff0000"},
                               {"value": 7, "opacity": 0, "color": [0, 0.5, 1]},
                               {"value": 9, "opacity": 0.25}])"),
      "t");
  ASSERT_EQ(tf.isosurfaces().size(), 3u);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].value, -3.5);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].opacity, 1.0);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].rgb.r, 1.0);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[0].rgb.g, 0.0);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[1].opacity, 0.0);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[1].rgb.g, 0.5);
  // Without "color" an isosurface is white.
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[2].rgb.r, 1.0);
  EXPECT_DOUBLE_EQ(tf.isosurfaces()[2].rgb.b, 1.0);
}

TEST_F(TransferFunctionJson, RejectsUnsortedPoints) {
  EXPECT_TRUE(names(error_for(doc(kColors, "[[0, 0], [0.6, 1], [0.4, 2]]")),
                    {path(), "attenuation[2].x", "increasing"}));
}

TEST_F(TransferFunctionJson, RejectsDuplicatePositions) {
  EXPECT_TRUE(names(error_for(doc("[[0, 0, 0, 0], [0.5, 1, 1, 1], [0.5, 0, 0, 0]]", kTau)),
                    {path(), "colors[2].x", "increasing"}));
}

TEST_F(TransferFunctionJson, RejectsNegativeTau) {
  EXPECT_TRUE(
      names(error_for(doc(kColors, R"([{"x": 0, "tau": -1}])")), {path(), "attenuation[0].tau"}));
}

TEST_F(TransferFunctionJson, RejectsPositionOutsideUnitInterval) {
  EXPECT_TRUE(
      names(error_for(doc(kColors, "[[0, 0], [1.5, 1]]")), {path(), "attenuation[1].x", "[0, 1]"}));
  EXPECT_TRUE(names(error_for(doc("[[-0.1, 0, 0, 0]]", kTau)), {path(), "colors[0].x"}));
}

TEST_F(TransferFunctionJson, RejectsColourOutsideUnitInterval) {
  EXPECT_TRUE(names(error_for(doc("[[0, 0, 0, 0], [1, 0, 1.2, 0]]", kTau)),
                    {path(), "colors[1]", "[0, 1]"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau,
                                  R"(, "isosurfaces": [{"value": 1, "opacity": 1,
                                                        "color": [0, 0, -1]}])")),
                    {path(), "isosurfaces[0]", "[0, 1]"}));
}

TEST_F(TransferFunctionJson, RejectsIsosurfaceOpacityOutsideUnitInterval) {
  for (const char* opacity : {"1.5", "-0.1"}) {
    const std::string iso =
        std::string(R"(, "isosurfaces": [{"value": 1, "opacity": )") + opacity + "}]";
    EXPECT_TRUE(
        names(error_for(doc(kColors, kTau, iso)), {path(), "isosurfaces[0].opacity", "[0, 1]"}));
  }
}

TEST_F(TransferFunctionJson, RejectsUnknownTopLevelKey) {
  EXPECT_TRUE(names(error_for(R"({"colours": [], "colors": [[0, 0, 0, 0]],
                                  "attenuation": [[0, 0]]})"),
                    {path(), "unknown key 'colours' at top level",
                     "expected domain, positions, colors, attenuation, isosurfaces"}));
}

TEST_F(TransferFunctionJson, RejectsUnknownKeyInPoint) {
  EXPECT_TRUE(names(error_for(doc(kColors, R"([{"x": 0, "tua": 1}])")),
                    {path(), "unknown key 'tua'", "attenuation[0]", "expected x, tau"}));
  EXPECT_TRUE(names(error_for(doc(R"([{"x": 0, "rgb": [0, 0, 0], "a": 1}])", kTau)),
                    {path(), "unknown key 'a'", "colors[0]"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "isosurfaces": [{"value": 1, "alpha": 1}])")),
                    {path(), "unknown key 'alpha'", "isosurfaces[0]"}));
}

TEST_F(TransferFunctionJson, RejectsMissingRequiredFields) {
  EXPECT_TRUE(names(error_for(R"({"attenuation": [[0, 0]]})"), {path(), "'colors'"}));
  EXPECT_TRUE(names(error_for(R"({"colors": [[0, 0, 0, 0]]})"), {path(), "'attenuation'"}));
  EXPECT_TRUE(names(error_for(doc(R"([{"x": 0}])", kTau)), {path(), "colors[0]", "'rgb'"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "isosurfaces": [{"value": 1}])")),
                    {path(), "isosurfaces[0]", "'opacity'"}));
}

TEST_F(TransferFunctionJson, RejectsWrongTypes) {
  const std::string three_colors = R"([[0, 0, 0, 0], [0.5, 1, 1, 1], {"x": 1, "rgb": )";
  EXPECT_TRUE(names(error_for(doc(three_colors + "[1, 1]}]", kTau)),
                    {path(), "colors[2].rgb must be an array of 3 numbers"}));
  EXPECT_TRUE(names(error_for(doc(three_colors + "true}]", kTau)),
                    {path(), "colors[2].rgb must be an array of 3 numbers"}));
  EXPECT_TRUE(names(error_for(doc(three_colors + "[1, \"1\", 1]}]", kTau)),
                    {path(), "colors[2].rgb must be an array of 3 numbers"}));
  EXPECT_TRUE(names(error_for(doc(kColors, R"([{"x": "0", "tau": 1}])")),
                    {path(), "attenuation[0].x must be a number"}));
  EXPECT_TRUE(names(error_for(doc(kColors, R"([{"x": 0, "tau": null}])")),
                    {path(), "attenuation[0].tau must be a number"}));
  EXPECT_TRUE(names(error_for(doc(kColors, "[[0, 1, 2]]")), {path(), "attenuation[0] must be"}));
  EXPECT_TRUE(names(error_for(doc("{}", kTau)), {path(), "colors must be an array"}));
  EXPECT_TRUE(names(error_for(doc(kColors, "3")), {path(), "attenuation must be an array"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "domain": [0])")),
                    {path(), "domain must be an array of 2 numbers"}));
  EXPECT_TRUE(
      names(error_for(doc(kColors, kTau, R"(, "positions": 1)")), {path(), "positions must be"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "positions": "world")")),
                    {path(), "positions must be", "'world'"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "isosurfaces": {"value": 1})")),
                    {path(), "isosurfaces must be an array"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau,
                                  R"(, "isosurfaces": [{"value": 1, "opacity": 1,
                                                        "color": "red"}])")),
                    {path(), "isosurfaces[0].color", "'red' is not a colour"}));
  EXPECT_TRUE(names(error_for("[1, 2]"), {path(), "top level must be a JSON object"}));
}

TEST_F(TransferFunctionJson, RejectsBadDomain) {
  EXPECT_TRUE(
      names(error_for(doc(kColors, kTau, R"(, "domain": [5, 5])")), {path(), "domain", "lo < hi"}));
}

TEST_F(TransferFunctionJson, RejectsDataPositionsWithoutDomain) {
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "positions": "data")")),
                    {path(), "positions", "domain"}));
}

TEST_F(TransferFunctionJson, RejectsDataPositionOutsideDomain) {
  EXPECT_TRUE(names(error_for(doc("[[0, 0, 0, 0], [300, 1, 1, 1]]", kTau,
                                  R"(, "positions": "data", "domain": [0, 255])")),
                    {path(), "colors[1].x = 300", "outside the domain [0, 255]"}));
}

TEST_F(TransferFunctionJson, RejectsDuplicateKeys) {
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "colors": [[0, 1, 1, 1]])")),
                    {path(), "duplicate key 'colors'"}));
  EXPECT_TRUE(names(error_for(doc(kColors, R"([{"x": 0, "tau": 1, "tau": 2}])")),
                    {path(), "duplicate key 'tau'"}));
}

TEST_F(TransferFunctionJson, RejectsInvalidJson) {
  EXPECT_TRUE(names(error_for("{\"colors\": [[0, 0, 0, 0],\n\"attenuation\" [[0, 0]]}"),
                    {path(), "invalid JSON", "line 2"}));
  EXPECT_TRUE(names(error_for("{\"colors\": [[0, 0, 0, 0]"), {path(), "invalid JSON"}));
}

TEST_F(TransferFunctionJson, RejectsTrailingGarbage) {
  EXPECT_TRUE(names(error_for(doc(kColors, kTau) + " }"), {path(), "invalid JSON"}));
  EXPECT_TRUE(names(error_for(doc(kColors, kTau) + doc(kColors, kTau)), {path(), "invalid JSON"}));
}

TEST_F(TransferFunctionJson, RejectsEmptyFile) {
  EXPECT_TRUE(names(error_for(""), {path(), "empty"}));
  EXPECT_TRUE(names(error_for(" \n\t\n"), {path(), "empty"}));
}

TEST_F(TransferFunctionJson, RejectsNonexistentFile) {
  const std::string missing = (dir_ / "missing.json").string();
  EXPECT_TRUE(names(error_reading(missing), {missing, "no such file"}));
}

TEST_F(TransferFunctionJson, RejectsDirectory) {
  fs::create_directory(dir_ / "folder.json");
  const std::string folder = (dir_ / "folder.json").string();
  EXPECT_TRUE(names(error_reading(folder), {folder, "directory"}));
}

TEST_F(TransferFunctionJson, RejectsUnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  const std::string locked = write(doc(kColors, kTau), "locked.json");
  fs::permissions(locked, fs::perms::none);
  EXPECT_TRUE(names(error_reading(locked), {locked, "cannot open", "ermission"}));
}

TEST_F(TransferFunctionJson, RejectsNumbersBeyondTheRangeOfDouble) {
  // JSON has no NaN or infinity; numbers beyond double's range are refused
  // where they stand.
  for (const std::string& bad :
       {doc(kColors, "[[0, 1e400]]"), doc("[[1e400, 0, 0, 0]]", kTau),
        doc("[[0, 0, -1e400, 0]]", kTau), doc(kColors, kTau, R"(, "domain": [0, 1e999])")}) {
    EXPECT_TRUE(names(error_for(bad), {path(), "invalid JSON: number overflow", "e"}));
  }
  // Finite ends whose difference is not: no position could be mapped.
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, R"(, "domain": [-1e308, 1e308])")),
                    {path(), "domain", "finite"}));
}

TEST_F(TransferFunctionJson, RejectsBinaryAndDeeplyNestedInput) {
  EXPECT_TRUE(
      names(error_for(std::string("{\"colors\": \0\xff\xfe\x01}", 16)), {path(), "invalid JSON"}));
  EXPECT_TRUE(names(error_for("\xef\xbb\xbf\x80\x81"), {path(), "invalid JSON"}));
  // Nesting far deeper than any stack could recurse: a clean error.
  EXPECT_TRUE(names(error_for(std::string(200000, '[')), {path(), "invalid JSON"}));
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_TRUE(names(error_for(doc(kColors, kTau, ", \"isosurfaces\": " + deep)),
                    {path(), "isosurfaces[0] must be an object"}));
}

TEST_F(TransferFunctionJson, ParseColorAcceptsHexAndTriples) {
  const glm::dvec3 hex = parse_color("#FF0080", "--bg");
  EXPECT_DOUBLE_EQ(hex.r, 1.0);
  EXPECT_DOUBLE_EQ(hex.g, 0.0);
  EXPECT_DOUBLE_EQ(hex.b, 128.0 / 255.0);
  const glm::dvec3 triple = parse_color("0.25, 1,0", "--bg");
  EXPECT_DOUBLE_EQ(triple.r, 0.25);
  EXPECT_DOUBLE_EQ(triple.g, 1.0);
  EXPECT_DOUBLE_EQ(triple.b, 0.0);
}

TEST_F(TransferFunctionJson, ParseColorRejectsMalformedText) {
  for (const char* text : {"", "#fff", "#gg0000", "#ff00001", "red", "1,1", "1,1,1,1", "0.5,1.5,0",
                           "-0.1,0,0", "nan,0,0", "0,0,x", "0,,0", "1,1,1,"}) {
    try {
      parse_color(text, "--background");
      ADD_FAILURE() << "accepted '" << text << "'";
    } catch (const InputError& e) {
      EXPECT_TRUE(names(e.what(), {"--background: '" + std::string(text) + "' is not a colour",
                                   "#rrggbb or r,g,b"}));
    }
  }
}

}  // namespace
// to_json writes what parse_transfer_function reads back to the same
// function, bit for bit: every built-in preset, and numbers with no short
// decimal form.
static void expect_same_function(const TransferFunction& a, const TransferFunction& b) {
  ASSERT_EQ(a.color_points().size(), b.color_points().size());
  for (std::size_t i = 0; i < a.color_points().size(); ++i) {
    EXPECT_EQ(a.color_points()[i].x, b.color_points()[i].x);
    EXPECT_EQ(a.color_points()[i].rgb, b.color_points()[i].rgb);
  }
  ASSERT_EQ(a.attenuation_points().size(), b.attenuation_points().size());
  for (std::size_t i = 0; i < a.attenuation_points().size(); ++i) {
    EXPECT_EQ(a.attenuation_points()[i].x, b.attenuation_points()[i].x);
    EXPECT_EQ(a.attenuation_points()[i].tau, b.attenuation_points()[i].tau);
  }
  ASSERT_EQ(a.isosurfaces().size(), b.isosurfaces().size());
  for (std::size_t i = 0; i < a.isosurfaces().size(); ++i) {
    EXPECT_EQ(a.isosurfaces()[i].value, b.isosurfaces()[i].value);
    EXPECT_EQ(a.isosurfaces()[i].opacity, b.isosurfaces()[i].opacity);
    EXPECT_EQ(a.isosurfaces()[i].rgb, b.isosurfaces()[i].rgb);
  }
  EXPECT_EQ(a.domain(), b.domain());
}

TEST(TransferFunctionToJson, ReadsBackToTheSameFunctionBitForBit) {
  std::vector<TransferFunction> all;
  for (const PresetInfo& p : builtin_presets()) all.push_back(builtin_preset(p.name));
  all.push_back(TransferFunction({{0.0, {0.1, 0.2, 0.3}}, {1.0 / 3.0, {0.1 + 0.2, 1.0, 0.0}}, {1.0, {1, 1, 1}}},
                                 {{0.0, 0.0}, {2.0 / 3.0, 1e-300}, {1.0, 12345.678901234567}},
                                 {{-1.0 / 7.0, 0.3, {1.0 / 9.0, 0.0, 1.0}}}, std::make_pair(-0.1, 1e9)));
  all.push_back(TransferFunction::default_for_volume());
  for (const TransferFunction& tf : all) {
    const std::string text = to_json(tf);
    const TransferFunction back = parse_transfer_function(text, "to_json");
    expect_same_function(tf, back);
    EXPECT_EQ(to_json(back), text);
  }
}

TEST(TransferFunctionToJson, ADefaultDomainIsWrittenOnlyWhereTheFunctionHasNone) {
  const TransferFunction none = TransferFunction::default_for_volume();
  ASSERT_FALSE(none.domain());
  EXPECT_FALSE(parse_transfer_function(to_json(none), "t").domain());
  const auto range = std::make_pair(-3.0, 7.5);
  EXPECT_EQ(parse_transfer_function(to_json(none, range), "t").domain(), range);
  const TransferFunction own(none.color_points(), none.attenuation_points(), {},
                             std::make_pair(1.0, 2.0));
  EXPECT_EQ(parse_transfer_function(to_json(own, range), "t").domain(), own.domain());
}

}  // namespace clrender
