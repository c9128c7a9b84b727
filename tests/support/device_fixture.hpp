#pragma once
#include <clrender/device.hpp>
#include <clrender/renderer.hpp>

namespace clrender::test {

/// The OpenCL device the kernel and render tests run on (CLRENDER_DEVICE
/// chooses; PoCL's CPU device on CI).
Device& shared_device();

/// One image from a fresh Renderer on the shared device.
Image render_image(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                   const RenderSettings& settings);

}  // namespace clrender::test
