#include "device_fixture.hpp"

namespace clrender::test {

Device& shared_device() {
  // One device per test process: context creation and kernel builds are the
  // slow part of a kernel test, and the program cache lives in the device.
  static Device device;
  return device;
}

Image render_image(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                   const RenderSettings& settings) {
  Renderer renderer(shared_device());
  renderer.set_volume(volume);
  renderer.set_transfer_function(tf);
  return renderer.render(camera, settings);
}

}  // namespace clrender::test
