// Image output: pixel values after the round trip through OpenImageIO, and
// that failures leave neither partial files nor clobbered ones.

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <clrender/error.hpp>
#include <clrender/io.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace clrender {
namespace {

namespace fs = std::filesystem;

class ImageIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("clrender-imageio-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  // Names in the scratch folder, to prove no temporary was left behind.
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path dir_;
};

void set(Image& image, int x, int y, float r, float g, float b, float a) {
  float* p = &image.rgba[(std::size_t(y) * image.width + x) * 4];
  p[0] = r;
  p[1] = g;
  p[2] = b;
  p[3] = a;
}

struct Readback {
  OIIO::ImageSpec spec;
  std::vector<std::uint8_t> bytes;
  std::vector<float> floats;
};

// Reads `path` back as stored: PNG alpha stays straight (OIIO would otherwise
// premultiply on read) and float data is read as float.
Readback read_back(const std::string& path, OIIO::TypeDesc type) {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  EXPECT_TRUE(in) << OIIO::geterror();
  Readback r;
  if (!in) return r;
  r.spec = in->spec();
  const std::size_t n = std::size_t(r.spec.width) * r.spec.height * r.spec.nchannels;
  bool ok = false;
  if (type == OIIO::TypeDesc::UINT8) {
    r.bytes.resize(n);
    ok = in->read_image(0, 0, 0, r.spec.nchannels, type, r.bytes.data());
  } else {
    r.floats.resize(n);
    ok = in->read_image(0, 0, 0, r.spec.nchannels, type, r.floats.data());
  }
  EXPECT_TRUE(ok) << in->geterror();
  in->close();
  return r;
}

std::string contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string error_writing(const std::string& path, const Image& image,
                          const std::optional<glm::dvec4>& background = std::nullopt) {
  try {
    write_image(path, image, background);
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no InputError writing " << path;
  return "";
}

bool has(const std::string& message, const std::string& part) {
  return message.find(part) != std::string::npos;
}

// A 2x2 image of known linear premultiplied values; their 8-bit sRGB straight
// equivalents are worked out by hand in the PNG test.
Image known_image() {
  Image image(2, 2);
  set(image, 0, 0, 0.5f, 0.2f, 0.001f, 1.0f);  // opaque
  set(image, 1, 0, 0.25f, 0.0f, 0.1f, 0.5f);   // straight (0.5, 0, 0.2), half alpha
  set(image, 0, 1, 0.0f, 0.0f, 0.0f, 0.0f);    // fully transparent
  set(image, 1, 1, 1.0f, 1.0f, 1.0f, 1.0f);    // opaque white
  return image;
}

TEST_F(ImageIo, WritesPngAsStraightAlphaSrgb) {
  const std::string out = file("known.png");
  write_image(out, known_image());
  const Readback r = read_back(out, OIIO::TypeDesc::UINT8);
  ASSERT_EQ(r.spec.width, 2);
  ASSERT_EQ(r.spec.height, 2);
  ASSERT_EQ(r.spec.nchannels, 4);
  EXPECT_EQ(r.spec.format, OIIO::TypeDesc::UINT8);
  EXPECT_EQ(std::string(r.spec.get_string_attribute("Software")), "clrender " CLRENDER_VERSION);
  // sRGB(0.5) = 0.7354 -> 188; sRGB(0.2) = 0.4845 -> 124; 0.001 is on the
  // linear segment: 12.92 * 0.001 * 255 = 3.29 -> 3.
  const std::vector<std::uint8_t> expected = {188, 124, 3,   255,  // (0, 0)
                                              188, 0,   124, 128,  // (1, 0): un-premultiplied
                                              0,   0,   0,   0,    // (0, 1)
                                              255, 255, 255, 255};
  EXPECT_EQ(r.bytes, expected);
}

TEST_F(ImageIo, WritesExrFloatsExactly) {
  Image image(3, 2);
  const std::vector<float> values = {
      0.1f, 1e-7f, 3.5f, 0.75f, 0.0f, 0.123456789f, 16.0f, 1.0f, 2e-3f, 0.5f,  0.25f, 0.333333f,
      1e6f, 0.0f,  0.0f, 0.3f,  0.7f, 0.6f,         0.2f,  0.9f, 0.01f, 0.02f, 0.03f, 0.04f};
  image.rgba = values;
  const std::string out = file("exact.exr");
  write_image(out, image);
  const Readback r = read_back(out, OIIO::TypeDesc::FLOAT);
  ASSERT_EQ(r.spec.width, 3);
  ASSERT_EQ(r.spec.height, 2);
  ASSERT_EQ(r.spec.nchannels, 4);
  EXPECT_EQ(r.spec.format, OIIO::TypeDesc::FLOAT);  // not half
  EXPECT_EQ(r.spec.channelnames, (std::vector<std::string>{"R", "G", "B", "A"}));
  EXPECT_EQ(r.spec.alpha_channel, 3);
  EXPECT_EQ(std::string(r.spec.get_string_attribute("Software")), "clrender " CLRENDER_VERSION);
  EXPECT_EQ(r.floats, values);  // bit-exact: premultiplied linear, unchanged
}

TEST_F(ImageIo, WritesFloatTiffExactly) {
  const Image image = known_image();
  const std::string out = file("known.tif");
  write_image(out, image);
  const Readback r = read_back(out, OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(r.spec.format, OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(r.floats, image.rgba);
}

TEST_F(ImageIo, CompositesPngOverBackground) {
  Image image(3, 1);
  set(image, 0, 0, 0.0f, 0.0f, 0.0f, 0.0f);  // transparent: shows the background
  set(image, 1, 0, 0.5f, 0.0f, 0.0f, 0.5f);  // half-covering red
  set(image, 2, 0, 0.2f, 0.2f, 0.2f, 1.0f);  // opaque: hides the background
  const std::string out = file("over.png");
  // The background is a display (sRGB-encoded) colour: #808080 stays 128.
  write_image(out, image, glm::dvec4(128 / 255.0, 128 / 255.0, 128 / 255.0, 1.0));
  Readback r = read_back(out, OIIO::TypeDesc::UINT8);
  // Middle pixel: 0.5 + 0.5 * lin(128/255) = 0.6079 -> 205 and 0.5 * 0.2158 = 0.1079 -> 92.
  EXPECT_EQ(r.bytes, (std::vector<std::uint8_t>{128, 128, 128, 255,  //
                                                205, 92, 92, 255,    //
                                                124, 124, 124, 255}));

  // White over half-red is pink: linear (1, 0.5, 0.5) -> (255, 188, 188).
  write_image(out, image, glm::dvec4(1.0, 1.0, 1.0, 1.0));
  r = read_back(out, OIIO::TypeDesc::UINT8);
  EXPECT_EQ(r.bytes[4], 255);
  EXPECT_EQ(r.bytes[5], 188);
  EXPECT_EQ(r.bytes[6], 188);
  EXPECT_EQ(r.bytes[7], 255);

  // A half-transparent background: straight colour stays white, alpha adds up.
  write_image(out, image, glm::dvec4(1.0, 1.0, 1.0, 0.5));
  r = read_back(out, OIIO::TypeDesc::UINT8);
  EXPECT_EQ(r.bytes[0], 255);
  EXPECT_EQ(r.bytes[3], 128);  // 0 + 1 * 0.5
  EXPECT_EQ(r.bytes[7], 191);  // 0.5 + 0.5 * 0.5 = 0.75 -> 191
  EXPECT_EQ(r.bytes[11], 255);
}

TEST_F(ImageIo, ExrIgnoresBackground) {
  const Image image = known_image();
  const std::string out = file("raw.exr");
  write_image(out, image, glm::dvec4(1.0, 0.0, 0.0, 1.0));
  EXPECT_EQ(read_back(out, OIIO::TypeDesc::FLOAT).floats, image.rgba);
}

TEST_F(ImageIo, RejectsUnsupportedExtension) {
  const std::string out = file("image.jpg");
  const std::string message = error_writing(out, known_image());
  EXPECT_TRUE(has(message, out)) << message;
  EXPECT_TRUE(has(message, "unsupported image format '.jpg'")) << message;
  EXPECT_TRUE(has(message, ".png")) << message;
  EXPECT_TRUE(has(error_writing(file("noextension"), known_image()), "unsupported image format"));
  EXPECT_TRUE(listing().empty());
}

TEST_F(ImageIo, WriteIntoMissingFolderLeavesNoFile) {
  const std::string out = file("missing/out.png");
  const std::string message = error_writing(out, known_image());
  EXPECT_TRUE(has(message, out)) << message;
  EXPECT_TRUE(has(message, "does not exist")) << message;
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
  EXPECT_TRUE(listing().empty());
}

TEST_F(ImageIo, FailedWriteKeepsExistingFile) {
  const std::string out = file("good.png");
  write_image(out, known_image());
  const std::string before = contents(out);
  ASSERT_FALSE(before.empty());

  Image broken(4, 4);
  broken.rgba.resize(10);  // inconsistent with 4x4
  const std::string message = error_writing(out, broken);
  EXPECT_TRUE(has(message, out)) << message;
  EXPECT_TRUE(has(message, "4x4")) << message;
  EXPECT_EQ(contents(out), before);
  EXPECT_EQ(listing(), std::vector<std::string>{"good.png"});

  // A bad background is refused the same way, before the file is touched.
  EXPECT_TRUE(has(error_writing(out, known_image(), glm::dvec4(0.0, 2.0, 0.0, 1.0)), "background"));
  EXPECT_TRUE(has(error_writing(out, Image()), "empty image"));
  EXPECT_EQ(contents(out), before);
  EXPECT_EQ(listing(), std::vector<std::string>{"good.png"});
}

TEST_F(ImageIo, ReplacesExistingFileWithoutLeavingTemporaries) {
  const std::string out = file("out.exr");
  Image first(1, 1);
  set(first, 0, 0, 0.1f, 0.2f, 0.3f, 0.4f);
  write_image(out, first);
  Image second(1, 1);
  set(second, 0, 0, 0.9f, 0.8f, 0.7f, 0.6f);
  write_image(out, second);
  EXPECT_EQ(read_back(out, OIIO::TypeDesc::FLOAT).floats, second.rgba);
  EXPECT_EQ(listing(), std::vector<std::string>{"out.exr"});
}

TEST_F(ImageIo, WritesNameNearLengthLimit) {
  // The temporary must not be longer than the longest legal target name.
  const std::string name = std::string(250, 'n') + ".png";
  write_image(file(name), known_image());
  EXPECT_EQ(listing(), std::vector<std::string>{name});
}

TEST_F(ImageIo, AcceptsUpperCaseExtension) {
  const std::string out = file("LOUD.PNG");
  write_image(out, known_image());
  EXPECT_EQ(read_back(out, OIIO::TypeDesc::UINT8).bytes.size(), 16u);
}

TEST_F(ImageIo, CheckImagePathAcceptsWritableTargets) {
  EXPECT_NO_THROW(check_image_path(file("a.png")));
  EXPECT_NO_THROW(check_image_path(file("a.exr")));
  EXPECT_NO_THROW(check_image_path(file("a.tiff")));
  write_image(file("exists.png"), known_image());
  EXPECT_NO_THROW(check_image_path(file("exists.png")));  // will be replaced
}

TEST_F(ImageIo, CheckImagePathRejectsBadTargets) {
  auto error_of = [](const std::string& path) -> std::string {
    try {
      check_image_path(path);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "accepted " << path;
    return "";
  };
  EXPECT_TRUE(has(error_of(file("a.bmp")), "unsupported image format '.bmp'"));
  EXPECT_TRUE(has(error_of(file("nowhere/a.png")), "does not exist"));
  fs::create_directory(dir_ / "folder.png");
  EXPECT_TRUE(has(error_of(file("folder.png")), "is a directory"));
  std::ofstream(dir_ / "plain") << "x";
  EXPECT_TRUE(has(error_of(file("plain/a.png")), "is not a folder"));
  const std::string message = error_of(file("nowhere/a.png"));
  EXPECT_TRUE(has(message, file("nowhere/a.png"))) << message;
}

TEST_F(ImageIo, CheckImagePathRejectsReadOnlyFolder) {
  if (::geteuid() == 0) GTEST_SKIP() << "root may write anywhere";
  fs::create_directory(dir_ / "locked");
  fs::permissions(dir_ / "locked", fs::perms::owner_read | fs::perms::owner_exec);
  const std::string out = file("locked/a.png");
  try {
    check_image_path(out);
    ADD_FAILURE() << "accepted " << out;
  } catch (const InputError& e) {
    EXPECT_TRUE(has(e.what(), "not writable")) << e.what();
  }
  EXPECT_THROW(write_image(out, known_image()), InputError);
  fs::permissions(dir_ / "locked", fs::perms::owner_all);
  EXPECT_TRUE(fs::is_empty(dir_ / "locked"));
}

// Metadata: read back with OpenImageIO, as any other tool would see it.
TEST_F(ImageIo, RecordsMetadataInEveryFormatThatHasRoom) {
  const ImageMetadata metadata{R"({"volume":"builtin:ramp","azimuth":30})",
                               R"({"volume":"builtin:ramp"})"};
  for (const char* name : {"m.png", "m.exr", "m.tif"}) {
    write_image(file(name), known_image(), std::nullopt, metadata);
    auto in = OIIO::ImageInput::open(file(name));
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.get_string_attribute("ImageDescription"), metadata.description) << name;
    EXPECT_EQ(std::string(spec.get_string_attribute("Software")), "clrender " CLRENDER_VERSION)
        << name;
    // TIFF has no tag for free-form attributes; it keeps the description.
    const std::string scene = spec.get_string_attribute("clrender:scene");
    EXPECT_EQ(scene, std::string(name) == "m.tif" ? "" : metadata.scene) << name;
  }
}

// Frames of distinct opaque colours, each read back from its own subimage.
TEST_F(ImageIo, WritesAnAnimatedGifFrameByFrame) {
  ASSERT_TRUE(AnimationWriter::supported());
  const float levels[3] = {0.0f, 0.2158605f, 1.0f};  // linear; sRGB bytes 0, 128, 255
  const std::uint8_t bytes[3] = {0, 128, 255};
  {
    AnimationWriter gif(file("a.gif"), 10.0);
    for (int f = 0; f < 3; ++f) {
      Image image(3, 2);
      for (int y = 0; y < 2; ++y) {
        for (int x = 0; x < 3; ++x) set(image, x, y, levels[f], levels[(f + 1) % 3], 0.0f, 1.0f);
      }
      gif.add_frame(image);
    }
    EXPECT_TRUE(listing().size() == 1 && listing()[0] != "a.gif");  // only the temporary
    gif.finish();
  }
  EXPECT_EQ(listing(), std::vector<std::string>{"a.gif"});
  auto in = OIIO::ImageInput::open(file("a.gif"));
  ASSERT_TRUE(in) << OIIO::geterror();
  int frames = 0;
  for (; in->seek_subimage(frames, 0); ++frames) {
    const OIIO::ImageSpec& spec = in->spec();
    ASSERT_EQ(spec.width, 3);
    ASSERT_EQ(spec.height, 2);
    const OIIO::ParamValue* rate = spec.find_attribute("FramesPerSecond", OIIO::TypeRational);
    ASSERT_NE(rate, nullptr);
    EXPECT_EQ(rate->get<int>(0), 100);  // GIF delays are in hundredths of a second
    EXPECT_EQ(rate->get<int>(1), 10);
    std::vector<std::uint8_t> px(std::size_t(spec.width) * spec.height * spec.nchannels);
    ASSERT_TRUE(in->read_image(frames, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, px.data()));
    // GIF quantises to a palette; two colours per frame survive exactly.
    EXPECT_EQ(px[0], bytes[frames]) << "frame " << frames;
    EXPECT_EQ(px[1], bytes[(frames + 1) % 3]) << "frame " << frames;
    EXPECT_EQ(px[2], 0);
  }
  EXPECT_EQ(frames, 3);
}

TEST_F(ImageIo, AnimationWriterRejectsBadInputAndLeavesNothingUnfinished) {
  EXPECT_THROW(AnimationWriter(file("a.png"), 10.0), InputError);
  EXPECT_THROW(AnimationWriter(file("a.gif"), 0.0), InputError);
  EXPECT_THROW(AnimationWriter(file("nowhere/a.gif"), 10.0), InputError);
  {
    AnimationWriter gif(file("b.gif"), 10.0);
    EXPECT_THROW(gif.finish(), InputError);  // no frame yet
    gif.add_frame(Image(4, 4));
    EXPECT_THROW(gif.add_frame(Image(4, 5)), InputError);
  }  // destroyed unfinished
  EXPECT_TRUE(listing().empty());
}

// srgb8_pixels converts by table (host/io/image_io.cpp); the bytes must be
// those of the curve itself: round(255 * sRGB(v)), the IEC 61966-2-1 curve
// written here again, on a dense sweep, random values, and the few doubles
// on either side of every byte's boundary.
TEST(ImageBytes, SrgbByTableEqualsTheCurve) {
  const auto curve = [](double c) {
    const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    return static_cast<std::uint8_t>(std::lround(std::min(1.0, std::max(0.0, s)) * 255.0));
  };
  const auto inverse = [](double s) {
    return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
  };
  std::vector<double> values;
  for (int i = 0; i <= (1 << 18); ++i) values.push_back(double(i) / (1 << 18));
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 100000; ++i) values.push_back(u(random));
  for (int b = 0; b < 255; ++b) {
    double v = inverse((b + 0.5) / 255.0);
    for (int k = 0; k < 8; ++k) v = std::nextafter(v, 0.0);
    for (int k = 0; k < 16; ++k, v = std::nextafter(v, 2.0)) values.push_back(std::min(v, 1.0));
  }
  Image image(int(values.size()), 1);
  for (std::size_t i = 0; i < values.size(); ++i) {
    for (int k = 0; k < 3; ++k) image.rgba[i * 4 + k] = 0.0f;
    image.rgba[i * 4 + 3] = 1.0f;
  }
  // Colour channels hold floats: compare on the floats the image holds.
  for (std::size_t i = 0; i < values.size(); ++i) image.rgba[i * 4] = float(values[i]);
  const std::vector<std::uint8_t> bytes = srgb8_pixels(image);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (bytes[i * 4] != curve(double(image.rgba[i * 4]))) ++differ;
  }
  EXPECT_EQ(differ, 0u) << "of " << values.size();
  // And on doubles between the floats: a float image cannot hold them, so
  // premultiplied colour over alpha makes them (c / a in double).
  Image half(int(values.size()), 1);
  for (std::size_t i = 0; i < values.size(); ++i) {
    half.rgba[i * 4] = float(values[i] * 0.75);
    half.rgba[i * 4 + 3] = 0.75f;
  }
  const std::vector<std::uint8_t> hb = srgb8_pixels(half);
  differ = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double straight = double(half.rgba[i * 4]) / double(half.rgba[i * 4 + 3]);
    if (hb[i * 4] != curve(std::min(1.0, straight))) ++differ;
  }
  EXPECT_EQ(differ, 0u) << "of " << values.size();
}

}  // namespace
}  // namespace clrender
