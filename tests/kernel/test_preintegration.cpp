// Device pre-integration tables against brute-force quadrature of their
// definitions in double (render/preintegration.cpp's reference_* functions).
#include <gtest/gtest.h>

#include <algorithm>
#include <clrender/renderer.hpp>
#include <cmath>
#include <random>

#include "device_fixture.hpp"
#include "render/preintegration.hpp"

using namespace clrender;
using namespace clrender::detail;

namespace {

struct NamedTf {
  const char* name;
  TransferFunction tf;
};

std::vector<NamedTf> test_tfs() {
  std::vector<NamedTf> v;
  v.push_back(
      {"smooth",
       TransferFunction({{0.0, {0.1, 0.2, 0.9}}, {0.5, {0.9, 0.9, 0.1}}, {1.0, {0.9, 0.1, 0.1}}},
                        {{0.0, 0.0}, {0.3, 2.0}, {0.7, 5.0}, {1.0, 0.5}})});
  // Total optical depth 50 over the domain: entries saturate, nothing overflows.
  v.push_back({"depth50",
               TransferFunction({{0.0, {1.0, 0.0, 0.0}}, {1.0, {0.0, 0.0, 1.0}}}, {{0.0, 50.0}})});
  // Narrow peaks, narrower than a table cell (1/255), with colour jumps.
  v.push_back({"narrow", TransferFunction({{0.0, {0.0, 0.0, 1.0}},
                                           {0.3, {0.0, 1.0, 0.0}},
                                           {0.302, {1.0, 0.0, 0.0}},
                                           {1.0, {1.0, 1.0, 0.0}}},
                                          {{0.0, 0.0},
                                           {0.299, 0.0},
                                           {0.3005, 800.0},
                                           {0.302, 0.0},
                                           {0.6, 0.0},
                                           {0.601, 300.0},
                                           {0.6015, 0.0},
                                           {1.0, 0.0}})});
  return v;
}

double max_channel_error(const glm::dvec4& a, const glm::dvec4& b) {
  return std::max(
      {std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b), std::abs(a.a - b.a)});
}

glm::dvec4 as_dvec4(const Float4& e) { return {e.x, e.y, e.z, e.w}; }

}  // namespace

TEST(Preintegration, ScaleInvariantTableMatchesBruteForceWithin1e4) {
  const int n = 256;
  auto& dev = test::shared_device().impl();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> index(0, n - 1);
  for (const NamedTf& c : test_tfs()) {
    const PreintegratedTable t = build_scale_invariant_table(dev, c.tf, n);
    const std::vector<Float4> table = read_table(dev, t.buffer, si_table_entries(n));
    double worst = 0.0;
    int checked = 0;
    auto check = [&](int f, int b) {
      const double sf = double(f) / (n - 1), sb = double(b) / (n - 1);
      const glm::dvec4 ref =
          reference_scale_invariant_entry(c.tf, sf, sb, 20 + int(100000 * std::abs(sb - sf)));
      worst = std::max(worst, max_channel_error(as_dvec4(table[si_table_index(n, f, b)]), ref));
      ++checked;
    };
    for (int i = 0; i < 300; ++i) check(index(rng), index(rng));
    for (int f : {0, 1, 77, 128, 254, 255}) {
      check(f, 0);
      check(f, n - 1);
      check(f, std::min(f + 1, n - 1));
    }
    EXPECT_LT(worst, 1e-4) << c.name << " (" << checked << " entries)";
  }
}

TEST(Preintegration, ScaleInvariantTableHasTransparentDiagonalSymmetricOpacityAsymmetricColour) {
  const int n = 64;
  auto& dev = test::shared_device().impl();
  const TransferFunction tf = test_tfs()[0].tf;
  const std::vector<Float4> t =
      read_table(dev, build_scale_invariant_table(dev, tf, n).buffer, si_table_entries(n));
  double colour_asymmetry = 0.0;
  for (int f = 0; f < n; ++f) {
    const glm::dvec4 d = as_dvec4(t[si_table_index(n, f, f)]);
    EXPECT_EQ(d.r, 0.0);
    EXPECT_EQ(d.a, 0.0);
    for (int b = 0; b < n; ++b) {
      const glm::dvec4 fb = as_dvec4(t[si_table_index(n, f, b)]);
      const glm::dvec4 bf = as_dvec4(t[si_table_index(n, b, f)]);
      EXPECT_NEAR(fb.a, bf.a, 2e-6);
      colour_asymmetry = std::max(colour_asymmetry, std::abs(fb.r - bf.r));
    }
  }
  // Colour is composited in traversal order: the two directions differ.
  EXPECT_GT(colour_asymmetry, 0.05);
}

// docs/theory.md §4.4, directly on the device's table: for f < m < b (s rising)
// and f > m > b (falling), entry (f, b) equals entry (f, m) with entry
// (m, b) composited behind it, for every transfer function of the set, so a
// ray may be cut anywhere. Colour is composited in traversal order, so
// reading the cells the wrong way round breaks it (table_rows_order_reversed).
TEST(Preintegration, ScaleInvariantTableIsAdditive) {
  const int n = 128;
  auto& dev = test::shared_device().impl();
  std::mt19937 rng(85);
  std::uniform_int_distribution<int> index(0, n - 1);
  for (const NamedTf& c : test_tfs()) {
    const std::vector<Float4> t =
        read_table(dev, build_scale_invariant_table(dev, c.tf, n).buffer, si_table_entries(n));
    const auto entry = [&](int f, int b) { return as_dvec4(t[si_table_index(n, f, b)]); };
    double worst = 0.0;
    int checked = 0;
    for (int i = 0; i < 2000; ++i) {
      int v[3] = {index(rng), index(rng), index(rng)};
      std::sort(v, v + 3);
      if (v[0] == v[1] || v[1] == v[2]) continue;
      if (i % 2) std::swap(v[0], v[2]);  // falling
      const glm::dvec4 front = entry(v[0], v[1]), back = entry(v[1], v[2]);
      const glm::dvec4 whole = entry(v[0], v[2]);
      const glm::dvec4 composed(glm::dvec3(front) + (1.0 - front.a) * glm::dvec3(back),
                                front.a + (1.0 - front.a) * back.a);
      worst = std::max(worst, max_channel_error(composed, whole));
      ++checked;
    }
    EXPECT_GT(checked, 1500);
    // float accumulation along a row: measured below 2e-6.
    EXPECT_LT(worst, 1e-5) << c.name;
    RecordProperty(std::string("worst_") + c.name, std::to_string(worst));
  }
}

TEST(Preintegration, ScaleInvariantTableOfDepthThousandsStaysFinite) {
  const int n = 128;
  auto& dev = test::shared_device().impl();
  const TransferFunction tf({{0.0, {1, 1, 1}}}, {{0.0, 5000.0}});
  const std::vector<Float4> t =
      read_table(dev, build_scale_invariant_table(dev, tf, n).buffer, si_table_entries(n));
  for (const Float4& e : t) {
    const glm::dvec4 p = as_dvec4(e);
    ASSERT_TRUE(std::isfinite(p.r) && std::isfinite(p.a));
    ASSERT_LE(p.a, 1.0);
  }
  EXPECT_NEAR(as_dvec4(t[si_table_index(n, 0, n - 1)]).a, 1.0, 1e-6);
}

TEST(Preintegration, StandardTableMatchesBruteForce) {
  const int n = 96, depth = 8;
  const double d = 0.05;
  auto& dev = test::shared_device().impl();
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> index(0, n - 1), slice(0, depth - 1);
  for (const NamedTf& c : test_tfs()) {
    const std::vector<Float4> t = read_table(
        dev, build_standard_table(dev, c.tf, n, depth, d).buffer, std::size_t(n) * n * depth);
    double worst = 0.0;
    for (int i = 0; i < 300; ++i) {
      const int f = index(rng), b = i % 10 == 0 ? f : index(rng), k = slice(rng);
      const double dk = d * k / (depth - 1);
      const glm::dvec4 ref =
          reference_standard_entry(c.tf, double(f) / (n - 1), double(b) / (n - 1), dk, 20000);
      worst =
          std::max(worst, max_channel_error(as_dvec4(t[(std::size_t(k) * n + f) * n + b]), ref));
    }
    // Opacity is exact (prefix sums); colour takes each of the 32 sub-steps'
    // tau-weighted mean and so misses self-attenuation inside a sub-step,
    // which only the narrow peaks (tau 800 over 0.0015) make visible.
    EXPECT_LT(worst, std::string(c.name) == "narrow" ? 1e-2 : 1e-3) << c.name;
  }
}

TEST(Preintegration, StandardTableDependsOnTheStepScaleInvariantDoesNot) {
  // The paper's point: the standard 2D table holds for one step only.
  const int n = 32;
  auto& dev = test::shared_device().impl();
  const TransferFunction tf = test_tfs()[0].tf;
  const auto a = read_table(dev, build_standard_table(dev, tf, n, 2, 0.05).buffer, 2 * n * n);
  const auto b = read_table(dev, build_standard_table(dev, tf, n, 2, 0.10).buffer, 2 * n * n);
  const std::size_t e = std::size_t(n) * n + 3 * n + 20;  // slice 1, f = 3, b = 20
  EXPECT_GT(std::abs(a[e].w - b[e].w), 0.01);
}

TEST(PreintegrationCache, ScaleInvariantTableSurvivesStepChangesStandardIsRebuilt) {
  const Volume volume = Volume::from_field(ProceduralField{FieldKind::MarschnerLobb}, 24);
  Renderer renderer = test::make_renderer(volume, test_tfs()[0].tf);
  Camera camera;
  RenderSettings s;
  s.width = s.height = 8;
  renderer.render(camera, s);
  EXPECT_TRUE(renderer.last_stats().table_rebuilt);
  for (double step : {0.25, 1.0, 0.7}) {
    s.step_voxels = step;
    renderer.render(camera, s);
    EXPECT_FALSE(renderer.last_stats().table_rebuilt) << "step " << step;
  }
  renderer.render(camera, s);  // a new camera or the same: no rebuild either
  EXPECT_FALSE(renderer.last_stats().table_rebuilt);
  renderer.set_volume(volume.scaled(3.0));
  renderer.render(camera, s);
  EXPECT_FALSE(renderer.last_stats().table_rebuilt) << "the scale-invariant table ignores scale";

  s.integral = Integral::Standard;
  renderer.render(camera, s);
  EXPECT_TRUE(renderer.last_stats().table_rebuilt);
  renderer.render(camera, s);
  EXPECT_FALSE(renderer.last_stats().table_rebuilt);
  s.step_voxels = 0.5;
  renderer.render(camera, s);
  EXPECT_TRUE(renderer.last_stats().table_rebuilt) << "the standard table holds for one step";

  renderer.set_transfer_function(TransferFunction::constant({1, 1, 1}, 1.0));
  s.integral = Integral::ScaleInvariant;
  renderer.render(camera, s);
  EXPECT_TRUE(renderer.last_stats().table_rebuilt) << "a new transfer function";
}
