#include "device_fixture.hpp"

namespace clrender::test {

Device& shared_device() {
  // One device per test process: context creation and kernel builds are the
  // slow part of a kernel test, and the program cache lives in the device.
  static Device device;
  return device;
}

}  // namespace clrender::test
