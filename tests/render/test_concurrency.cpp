// Thread-safety rules (README "Robustness"): a Device may be shared by
// renderers on several threads; a Renderer is used by one thread at a time.
// Renders made concurrently must be bit-identical to the same renders made
// one after another.
#include <gtest/gtest.h>

#include <clrender/renderer.hpp>
#include <functional>
#include <thread>
#include <vector>

#include "image_compare.hpp"

using namespace clrender;

namespace {

struct Scene {
  Volume volume;
  TransferFunction tf;
  Camera camera;
  RenderSettings settings;
};

// Different volumes, integrals and classifications, so the threads build
// different programs and tables at the same time; two of them share a
// program, so two threads also ask the cache for the same one at once.
std::vector<Scene> scenes() {
  std::vector<Scene> out;
  const TransferFunction iso = TransferFunction::isosurfaces_only({{0.5, 0.4, {1.0, 0.6, 0.2}}});
  const TransferFunction haze({{0.0, {0.2, 0.4, 1.0}}, {1.0, {1.0, 0.3, 0.1}}},
                              {{0.0, 0.0}, {0.5, 4.0}, {1.0, 1.0}});
  for (int i = 0; i < 4; ++i) {
    Scene s{Volume::from_field(
                ProceduralField{i % 2 ? FieldKind::Sphere : FieldKind::MarschnerLobb}, 24),
            i < 2 ? iso : haze, Camera{}, RenderSettings{}};
    s.camera.azimuth_deg = 20.0 * i;
    s.settings.width = s.settings.height = 40;
    s.settings.table_size = 64;
    if (i == 2) s.settings.integral = Integral::Standard;
    if (i == 3) s.settings.classification = Classification::Post;
    out.push_back(std::move(s));
  }
  return out;
}

Image render_on(Device& device, const Scene& s) {
  Renderer renderer(device);
  renderer.set_volume(s.volume);
  renderer.set_transfer_function(s.tf);
  return renderer.render(s.camera, s.settings);
}

// Runs one job per thread, all at once; rethrows the first failure here.
void run_in_threads(const std::vector<std::function<void()>>& jobs) {
  std::vector<std::exception_ptr> errors(jobs.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    threads.emplace_back([&, i] {
      try {
        jobs[i]();
      } catch (...) {
        errors[i] = std::current_exception();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

void expect_identical(const Image& a, const Image& b, std::size_t scene) {
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  EXPECT_EQ(a.rgba, b.rgba) << "scene " << scene << ": " << test::compare(a, b, 0.0).describe();
  EXPECT_GT(test::max_alpha(a), 0.05) << "scene " << scene << " is blank";
}

}  // namespace

TEST(Concurrency, RenderersSharingOneDeviceMatchSequentialRenders) {
  const std::vector<Scene> all = scenes();
  Device device;  // fresh: its program cache is cold, so the threads build concurrently
  std::vector<Image> parallel(all.size());
  std::vector<std::function<void()>> jobs;
  for (std::size_t i = 0; i < all.size(); ++i) {
    jobs.push_back([&, i] { parallel[i] = render_on(device, all[i]); });
  }
  run_in_threads(jobs);
  for (std::size_t i = 0; i < all.size(); ++i) {
    expect_identical(parallel[i], render_on(device, all[i]), i);
  }
}

TEST(Concurrency, OneDevicePerThreadMatchesSequentialRenders) {
  const std::vector<Scene> all = scenes();
  std::vector<Image> parallel(2);
  run_in_threads({[&] {
                    Device d;
                    parallel[0] = render_on(d, all[0]);
                  },
                  [&] {
                    Device d;
                    parallel[1] = render_on(d, all[2]);
                  }});
  Device device;
  expect_identical(parallel[0], render_on(device, all[0]), 0);
  expect_identical(parallel[1], render_on(device, all[2]), 2);
}

TEST(Concurrency, OneRendererReusedAcrossThreadsInTurnMatches) {
  // A Renderer may move between threads as long as one uses it at a time.
  const std::vector<Scene> all = scenes();
  Device device;
  Renderer renderer(device);
  renderer.set_volume(all[0].volume);
  renderer.set_transfer_function(all[0].tf);
  Image first, second;
  std::thread([&] { first = renderer.render(all[0].camera, all[0].settings); }).join();
  std::thread([&] { second = renderer.render(all[1].camera, all[0].settings); }).join();
  expect_identical(first, render_on(device, all[0]), 0);
  Scene moved = all[0];
  moved.camera = all[1].camera;
  expect_identical(second, render_on(device, moved), 1);
}
