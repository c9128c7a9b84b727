#pragma once
#include <clrender/device.hpp>

namespace clrender::test {

/// The OpenCL device the kernel and render tests run on (CLRENDER_DEVICE
/// chooses; PoCL's CPU device on CI).
Device& shared_device();

}  // namespace clrender::test
