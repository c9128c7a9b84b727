#include "device_fixture.hpp"

#include <utility>

namespace clrender::test {

Device& shared_device() {
  // One device per test process: context creation and kernel builds are the
  // slow part of a kernel test, and the program cache lives in the device.
  static Device device;
  return device;
}

Renderer make_renderer(const Volume& volume, const TransferFunction& tf) {
  Renderer renderer(shared_device());
  renderer.set_volume(volume);
  renderer.set_transfer_function(tf);
  return renderer;
}

Image render_image(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                   const RenderSettings& settings, const RenderTuning& tuning) {
  return make_renderer(volume, tf).render(camera, settings, tuning);
}

RenderedAndReference render_and_reference(const Volume& volume, const TransferFunction& tf,
                                          const Camera& camera, const RenderSettings& settings,
                                          const RenderTuning& tuning) {
  Renderer renderer = make_renderer(volume, tf);
  Image image = renderer.render(camera, settings, tuning);
  return {std::move(image), renderer.last_stats(), render_reference(volume, tf, camera, settings)};
}

}  // namespace clrender::test
